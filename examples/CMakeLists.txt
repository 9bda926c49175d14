# Example programs: they use only the public API (#include <hydrofiber.h>) and
# link the library as an outside program would.
foreach(ex paper_scenes single_fiber)
  add_executable(example_${ex} c/${ex}.c)
  set_target_properties(example_${ex} PROPERTIES C_EXTENSIONS OFF)
  target_compile_features(example_${ex} PRIVATE c_std_11)
  target_link_libraries(example_${ex} PRIVATE hydrofiber::hydrofiber hf_build_flags m)
endforeach()

# The paper's reproduction (hf-paper) and the benchmarks (hf-bench): programs of
# the source tree, run from the build tree (build/bin), not installed. They share
# examples/common (the embedded scene files, observables.csv by column, runs
# into folders, gnuplot without a shell).
add_library(hf_example STATIC common/example.c ${HF_DEMO_SCENES_C})
set_target_properties(hf_example PROPERTIES C_EXTENSIONS OFF)
target_compile_features(hf_example PUBLIC c_std_11)
target_compile_definitions(hf_example PUBLIC _POSIX_C_SOURCE=200809L)
target_include_directories(hf_example PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/common)
target_link_libraries(hf_example PUBLIC hydrofiber::hydrofiber m PRIVATE hf_build_flags)

add_executable(hf_paper paper/paper.c)
add_executable(hf_bench bench/main.c bench/mobility.c bench/steppers.c bench/long.c)
# hf-bench times a bare LAPACK factorisation as the baseline of the multipole cost
target_link_libraries(hf_bench PRIVATE PkgConfig::HF_LAPACKE PkgConfig::HF_OPENBLAS)
foreach(t hf_paper hf_bench)
  string(REPLACE "_" "-" _name ${t})
  set_target_properties(${t} PROPERTIES OUTPUT_NAME ${_name} C_EXTENSIONS OFF
                        RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_link_libraries(${t} PRIVATE hf_example hf_build_flags m)
endforeach()

# Benchmark of the Rotne-Prager apply (not a test): hydrofiber-rp-bench [M ...]
add_executable(hydrofiber_rp_bench bench/rp_apply.c)
set_target_properties(hydrofiber_rp_bench PROPERTIES OUTPUT_NAME hydrofiber-rp-bench C_EXTENSIONS OFF
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_compile_features(hydrofiber_rp_bench PRIVATE c_std_11)
target_compile_definitions(hydrofiber_rp_bench PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(hydrofiber_rp_bench PRIVATE hydrofiber::hydrofiber hf_build_flags m)

# The sweep of the experiment's protocol: on MPI when found (optional dependency).
add_executable(hydrofiber_sweep sweep/sweep.c)
set_target_properties(hydrofiber_sweep PROPERTIES OUTPUT_NAME hydrofiber-sweep C_EXTENSIONS OFF
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_compile_features(hydrofiber_sweep PRIVATE c_std_11)
target_compile_definitions(hydrofiber_sweep PRIVATE _POSIX_C_SOURCE=200809L)
target_link_libraries(hydrofiber_sweep PRIVATE hydrofiber::hydrofiber hf_build_flags m)
find_package(MPI COMPONENTS C QUIET)
if(MPI_C_FOUND)
  target_link_libraries(hydrofiber_sweep PRIVATE MPI::MPI_C)
  target_compile_definitions(hydrofiber_sweep PRIVATE HF_SWEEP_MPI)
  message(STATUS "hydrofiber: sweep driver built with MPI")
else()
  message(STATUS "hydrofiber: MPI not found, the sweep driver runs in one process (Debian: libopenmpi-dev)")
endif()
if(BUILD_TESTING AND HF_BUILD_TESTS)
  # A reduced sweep (a few RP runs, every run listed); with MPI also on two
  # processes, and the two outputs must be identical (the runs' generators do
  # not depend on the rank). Its numbers are checked (sweep/check_sweep.sh): the
  # pairs at deviation scale 0 against the exact Rotne-Prager fall, the table
  # against a recount of the listed runs.
  set(_sweep_args --runs 3 --beads 2,4 --scales 1,0 --mobility rp --depth 40 --list)
  string(JOIN " " _sweep_str ${_sweep_args})
  set(_sweep_check "bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep/check_sweep.sh")
  if(MPI_C_FOUND)
    add_test(NAME sweep_mpi COMMAND sh -c "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 --oversubscribe $<TARGET_FILE:hydrofiber_sweep> ${_sweep_str} > sweep2.txt && $<TARGET_FILE:hydrofiber_sweep> ${_sweep_str} > sweep1.txt && cmp sweep1.txt sweep2.txt && ${_sweep_check} sweep2.txt 40")
  else()
    add_test(NAME sweep_mpi COMMAND sh -c "$<TARGET_FILE:hydrofiber_sweep> ${_sweep_str} > sweep1.txt && ${_sweep_check} sweep1.txt 40")
  endif()
  set_tests_properties(sweep_mpi PROPERTIES LABELS "examples;mpi")
endif()

# A plug-in mobility (Rotne-Prager-Blake near a wall) and a plug-in potential
# with its Jacobian, written outside the library on its public API; the program
# checks its printed numbers (exit status 1 on a failed check).
add_executable(example_wall_mobility c/wall_mobility.c)
set_target_properties(example_wall_mobility PROPERTIES C_EXTENSIONS OFF)
target_compile_features(example_wall_mobility PRIVATE c_std_11)
target_link_libraries(example_wall_mobility PRIVATE hydrofiber::hydrofiber hf_build_flags m)
if(BUILD_TESTING AND HF_BUILD_TESTS)
  add_test(NAME example_wall_mobility COMMAND example_wall_mobility)
  set_tests_properties(example_wall_mobility PROPERTIES LABELS "examples" ENVIRONMENT "OPENBLAS_NUM_THREADS=1"
                       PASS_REGULAR_EXPRESSION "wall_mobility: all checks passed" FAIL_REGULAR_EXPRESSION "FAILED")
endif()

# Clouds of fibers (issue 12 §3): scene generator, initial speed against the drop
# limit, runs with cloud observables: hydrofiber-cloud generate|speed|check|run.
add_executable(hydrofiber_cloud cloud/cloud.c)
set_target_properties(hydrofiber_cloud PROPERTIES OUTPUT_NAME hydrofiber-cloud C_EXTENSIONS OFF
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_compile_features(hydrofiber_cloud PRIVATE c_std_11)
target_link_libraries(hydrofiber_cloud PRIVATE hf_example hydrofiber::hydrofiber hf_build_flags m)
if(BUILD_TESTING AND HF_BUILD_TESTS)
  add_test(NAME example_cloud_drop_limit COMMAND hydrofiber_cloud check)
  set_tests_properties(example_cloud_drop_limit PROPERTIES LABELS "examples" ENVIRONMENT "OPENBLAS_NUM_THREADS=1"
                       PASS_REGULAR_EXPRESSION "cloud check: all checks passed" FAIL_REGULAR_EXPRESSION "FAILED")
  # The generator refuses to overwrite a file, and a cloud that cannot fit.
  add_test(NAME example_cloud_no_overwrite
           COMMAND hydrofiber_cloud generate --fibers 4 --out ${PROJECT_SOURCE_DIR}/examples/scenes/cloud.scene)
  set_tests_properties(example_cloud_no_overwrite PROPERTIES LABELS "examples"
                       PASS_REGULAR_EXPRESSION "File exists \\(use --overwrite")
  add_test(NAME example_cloud_no_fit COMMAND hydrofiber_cloud generate --fibers 200 --radius 3 --out cloud-nofit.scene)
  set_tests_properties(example_cloud_no_fit PROPERTIES LABELS "examples" PASS_REGULAR_EXPRESSION "do not fit in R = 3")
  # A short run writes its observables and ends at t_end; a tiny CPU budget ends it after its first step.
  add_test(NAME example_cloud_run
           COMMAND hydrofiber_cloud run --fibers 8 --t-end 4 --dt-out 1 --snapshots 3 --repulsion 1 --out cloud-run --overwrite)
  set_tests_properties(example_cloud_run PROPERTIES LABELS "examples" ENVIRONMENT "OPENBLAS_NUM_THREADS=1"
                       PASS_REGULAR_EXPRESSION "cloud.csv: t = 4, [0-9]+ steps \\([0-9]+ rejected\\), stop reason 1")
  add_test(NAME example_cloud_run_budget
           COMMAND hydrofiber_cloud run --fibers 8 --t-end 4 --dt-out 1 --cpu-budget 1e-9 --out cloud-run-budget --overwrite)
  set_tests_properties(example_cloud_run_budget PROPERTIES LABELS "examples" ENVIRONMENT "OPENBLAS_NUM_THREADS=1"
                       PASS_REGULAR_EXPRESSION "cloud.csv: t = [0-9.e-]+, 1 steps \\([0-9]+ rejected\\), stop reason 5")
  add_test(NAME example_cloud_bad_snapshots COMMAND hydrofiber_cloud run --snapshots 1 --out cloud-run-bad)
  set_tests_properties(example_cloud_bad_snapshots PROPERTIES LABELS "examples" PASS_REGULAR_EXPRESSION "bad --snapshots '1'")
endif()

# Benchmark of the multipole evaluator on clouds (issue 12 §4; not a test):
# hydrofiber-clouds-bench [--out DIR] [--big]; writes the page docs/clouds-bench.md.
add_executable(hydrofiber_clouds_bench bench/clouds.c)
set_target_properties(hydrofiber_clouds_bench PROPERTIES OUTPUT_NAME hydrofiber-clouds-bench C_EXTENSIONS OFF
                      RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
target_compile_features(hydrofiber_clouds_bench PRIVATE c_std_11)
target_link_libraries(hydrofiber_clouds_bench PRIVATE hf_example hydrofiber::hydrofiber hf_build_flags m
                      PkgConfig::HF_LAPACKE PkgConfig::HF_OPENBLAS)
# the CLI whose `mobility --apply` call the benchmark times (a sibling binary)
add_dependencies(hydrofiber_clouds_bench hydrofiber_cli)
