# Two-sphere Jeffrey-Onishi functions.
hf_add_unit_test(jeffrey_onishi test_jeffrey_onishi.c)

# The committed table must be what the generator in the tree produces: regenerate it into the
# build tree (fixture), then compare number by number (the last bits depend on the machine's libm).
add_test(NAME jeffrey_onishi_tables_generate
  COMMAND hf_gen_jo_tables ${CMAKE_CURRENT_BINARY_DIR}/jo_tables_regenerated.c)
set_tests_properties(jeffrey_onishi_tables_generate PROPERTIES
  FIXTURES_SETUP hf_jo_tables LABELS "unit;generated" TIMEOUT 900)
add_test(NAME jeffrey_onishi_tables
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/generated/compare_tables.sh
    ${CMAKE_CURRENT_BINARY_DIR}/jo_tables_regenerated.c
    ${PROJECT_SOURCE_DIR}/lib/multipole/jo_tables.c)
set_tests_properties(jeffrey_onishi_tables PROPERTIES
  FIXTURES_REQUIRED hf_jo_tables LABELS "unit;generated")
