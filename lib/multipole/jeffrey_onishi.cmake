# Two-sphere Jeffrey-Onishi functions (equal spheres): evaluator, singular parts, generated tables.
list(APPEND HF_SOURCES
  multipole/jeffrey_onishi.c
  multipole/jeffrey_onishi_sing.c
  multipole/jo_tables.c)

# Generator of multipole/jo_tables.c (build-time tool; the ctest jeffrey_onishi_tables reruns it
# and compares its output with the committed file).
add_executable(hf_gen_jo_tables
  ${CMAKE_CURRENT_SOURCE_DIR}/multipole/gen_jo_tables.c
  ${CMAKE_CURRENT_SOURCE_DIR}/multipole/jeffrey_onishi_sing.c)
set_target_properties(hf_gen_jo_tables PROPERTIES C_EXTENSIONS OFF)
target_compile_features(hf_gen_jo_tables PRIVATE c_std_11)
target_include_directories(hf_gen_jo_tables PRIVATE
  ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/include ${PROJECT_BINARY_DIR}/include)
target_link_libraries(hf_gen_jo_tables PRIVATE hf_build_flags m)
