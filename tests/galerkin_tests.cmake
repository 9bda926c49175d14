# Tests of the Galerkin multipole mobility (lib/multipole/galerkin*.c).
hf_add_unit_test(galerkin test_galerkin.c LABELS multipole)

# Benchmark (not a test): galerkin_bench [L] [n] [reps]
add_executable(galerkin_bench ${CMAKE_CURRENT_SOURCE_DIR}/galerkin_bench.c)
set_target_properties(galerkin_bench PROPERTIES C_EXTENSIONS OFF)
target_compile_features(galerkin_bench PRIVATE c_std_11)
target_compile_definitions(galerkin_bench PRIVATE _POSIX_C_SOURCE=200809L)
target_include_directories(galerkin_bench PRIVATE ${PROJECT_SOURCE_DIR}/lib)
target_link_libraries(galerkin_bench PRIVATE ${HF_TEST_LIB} hf_build_flags m)

# Matrix-free engine and cell lists against the dense path (lib/multipole/galerkin_matfree.c, cells.c).
hf_add_unit_test(matfree test_matfree.c LABELS multipole)
# Its pair loops on 1..4 threads: the same bits (and the setter hf_mobility_set_threads).
hf_add_unit_test(matfree_threads test_matfree_threads.c LABELS multipole)
target_compile_definitions(test_matfree_threads PRIVATE HF_TEST_OPENMP=$<BOOL:${HF_WITH_OPENMP}>)
# Its far field through the FMM against every pair exactly and the dense path.
hf_add_unit_test(matfree_far test_matfree_far.c LABELS multipole)
# Laplace expansions and the fast multipole method of the far field (lib/multipole/laplace.c).
hf_add_unit_test(laplace test_laplace.c LABELS multipole)

# Exact maps Galerkin unknowns <-> Laplace expansions (lib/multipole/galerkin_far.c)
# against the exact pair blocks.
hf_add_unit_test(galerkin_far test_galerkin_far.c LABELS multipole)

# Benchmarks (not tests), built with the tests on the internal API:
#   matfree_bench L tol dense_max M1 [M2 ...] (tol 0: default): against the dense path
#   matfree_threads_bench T reps mem_MB M1 [M2 ...]: 1 thread against T (docs/THREADS.md)
#   matfree_far_bench L exact_max M1 [M2 ...]: FMM far field against every pair exactly
#   galerkin_far_bench [Lmin [Lmax [spheres]]]: the far-field maps per sphere (docs/galerkin-far.md)
#   laplace_bench [leaf [sample [n ...]]]: the Laplace FMM (docs/laplace-fmm.md)
foreach(_b matfree_bench matfree_threads_bench matfree_far_bench galerkin_far_bench laplace_bench)
  add_executable(${_b} ${CMAKE_CURRENT_SOURCE_DIR}/${_b}.c)
  set_target_properties(${_b} PROPERTIES C_EXTENSIONS OFF)
  target_compile_features(${_b} PRIVATE c_std_11)
  target_compile_definitions(${_b} PRIVATE _POSIX_C_SOURCE=200809L)
  target_include_directories(${_b} PRIVATE ${PROJECT_SOURCE_DIR}/lib ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${_b} PRIVATE ${HF_TEST_LIB} hf_build_flags m)
endforeach()
