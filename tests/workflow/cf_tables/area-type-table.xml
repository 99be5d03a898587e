<?xml version="1.0"?>
<!-- Empty CF area type table for the offline CF checker: ipmc's files use no area_type. -->
<area_type_table>
  <version_number>0</version_number>
  <date>none (empty offline table)</date>
</area_type_table>
