<?xml version="1.0"?>
<!-- Empty CF region list for the offline CF checker: ipmc's files name no region. -->
<standardized_region_list>
  <version_number>0</version_number>
  <date>none (empty offline table)</date>
</standardized_region_list>
