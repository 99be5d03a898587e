<?xml version="1.0"?>
<!-- Empty CF standard name table for the offline CF checker (tests/workflow/test_cf_conventions.py):
     ipmc's files carry no standard_name, so any standard_name would be reported as unknown. -->
<standard_name_table>
  <version_number>0</version_number>
  <last_modified>none (empty offline table)</last_modified>
</standard_name_table>
