pkg_check_modules(HF_CMOCKA IMPORTED_TARGET cmocka)
if(NOT HF_CMOCKA_FOUND)
  message(FATAL_ERROR "hydrofiber: cmocka not found (Debian: apt-get install libcmocka-dev), "
                      "or configure with -DHF_BUILD_TESTS=OFF")
endif()

# hf_add_unit_test(NAME src... [LABELS l...]): one cmocka executable per module,
# linked to the static library so that internal hf__ functions can be tested.
function(hf_add_unit_test name)
  cmake_parse_arguments(T "" "" "LABELS" ${ARGN})
  add_executable(test_${name} ${T_UNPARSED_ARGUMENTS})
  set_target_properties(test_${name} PROPERTIES C_EXTENSIONS OFF)
  target_compile_features(test_${name} PRIVATE c_std_11)
  target_compile_definitions(test_${name} PRIVATE _POSIX_C_SOURCE=200809L
                             HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(test_${name} PRIVATE ${PROJECT_SOURCE_DIR}/lib ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_${name} PRIVATE ${HF_TEST_LIB} PkgConfig::HF_CMOCKA hf_build_flags m)
  add_test(NAME ${name} COMMAND test_${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "OPENBLAS_NUM_THREADS=1" LABELS "unit;${T_LABELS}")
endfunction()

hf_add_unit_test(errors test_errors.c)
hf_add_unit_test(potentials test_potentials.c)
hf_add_unit_test(rpy test_rpy.c)
hf_add_unit_test(steppers test_steppers.c)
hf_add_unit_test(observables test_observables.c)
hf_add_unit_test(physics test_physics.c)
hf_add_unit_test(scene test_scene.c)
hf_add_unit_test(materials test_materials.c)
hf_add_unit_test(multipole test_multipole.c LABELS multipole)
hf_add_unit_test(lubrication_cutoff test_lubrication_cutoff.c LABELS multipole)
target_compile_definitions(test_lubrication_cutoff PRIVATE HF_CLI="$<TARGET_FILE:hydrofiber_cli>")
add_dependencies(test_lubrication_cutoff hydrofiber_cli)

# Multipole modules register their own tests (each file owns its list).
include(${CMAKE_CURRENT_SOURCE_DIR}/jeffrey_onishi_tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/galerkin_tests.cmake)

include(${CMAKE_CURRENT_SOURCE_DIR}/cli_tests.cmake)
if(HF_BUILD_EXAMPLES)
  include(${CMAKE_CURRENT_SOURCE_DIR}/example_tests.cmake)
endif()
# Consumers and hardening: header checks, C++, Fortran, fuzzers, API table (each file owns its list).
include(${CMAKE_CURRENT_SOURCE_DIR}/bindings_tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/fuzz_tests.cmake)
# Stiff steppers, mobility reuse, checkpoints, stability suite.
include(${CMAKE_CURRENT_SOURCE_DIR}/stepper_tests.cmake)
# Plug-in evaluators and potentials, the mobility cache.
include(${CMAKE_CURRENT_SOURCE_DIR}/plugin_tests.cmake)

# docs/api.md is generated from the public headers: it must be current, and
# every exported function must carry a doc comment.
set(HF_PUBLIC_HEADERS common.h system.h potential.h mobility.h evaluator.h stepper.h observables.h scene.h)
list(TRANSFORM HF_PUBLIC_HEADERS PREPEND ${PROJECT_SOURCE_DIR}/include/hydrofiber/)
add_test(NAME api_doc COMMAND sh -c "awk -f '${PROJECT_SOURCE_DIR}/docs/gen_api.awk' \"$@\" > api.md.new && cmp api.md.new '${PROJECT_SOURCE_DIR}/docs/api.md' || { echo 'docs/api.md is stale: regenerate it with awk -f docs/gen_api.awk include/hydrofiber/{common,system,potential,mobility,evaluator,stepper,observables,scene}.h > docs/api.md'; exit 1; }" sh ${HF_PUBLIC_HEADERS})
set_tests_properties(api_doc PROPERTIES LABELS "docs")
# the shipped documentation is self-contained: no pointer to unpublished notes, every
# named *.md (and numbered section) exists
add_test(NAME doc_links COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_doc_links.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(doc_links PROPERTIES LABELS "docs")

# An installed library used from outside: find_package and pkg-config, shared and static.
# (Not in sanitizer builds: an outside program would need the sanitizer runtime too.)
if(NOT HF_SANITIZE)
  add_test(NAME install_consumer COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer.sh
           ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_C_COMPILER})
  set_tests_properties(install_consumer PROPERTIES LABELS "install")
  # README "Using it": its program, command and CMake file as written, against an install
  add_test(NAME readme_program COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme_program.sh
           ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${CMAKE_C_COMPILER})
  set_tests_properties(readme_program PROPERTIES LABELS "install" ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()

# The C examples run, and their printed numbers match independent values.
if(HF_BUILD_EXAMPLES)
  add_executable(test_example_outputs test_example_outputs.c)
  set_target_properties(test_example_outputs PROPERTIES C_EXTENSIONS OFF)
  target_compile_features(test_example_outputs PRIVATE c_std_11)
  target_compile_definitions(test_example_outputs PRIVATE _POSIX_C_SOURCE=200809L HF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                             EXAMPLE_PAPER_SCENES="$<TARGET_FILE:example_paper_scenes>"
                             EXAMPLE_SINGLE_FIBER="$<TARGET_FILE:example_single_fiber>")
  target_include_directories(test_example_outputs PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(test_example_outputs PRIVATE hydrofiber::hydrofiber PkgConfig::HF_CMOCKA hf_build_flags m)
  add_dependencies(test_example_outputs example_paper_scenes example_single_fiber)
  add_test(NAME example_paper_scenes COMMAND test_example_outputs paper_scenes)
  add_test(NAME example_single_fiber COMMAND test_example_outputs single_fiber)
  set_tests_properties(example_paper_scenes example_single_fiber PROPERTIES LABELS "examples"
                       ENVIRONMENT "OPENBLAS_NUM_THREADS=1")
endif()

# The build options' defaults (BUILD_SHARED_LIBS, HF_WERROR off unless asked), by configuring.
add_test(NAME build_options COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_build_options.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(build_options PROPERTIES LABELS "build")

# Only hf_ symbols are exported; no mutable global state.
if(HF_BUILD_SHARED AND HF_BUILD_STATIC)
  add_test(NAME symbols COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.sh
           $<TARGET_FILE:hydrofiber> $<TARGET_FILE:hydrofiber_static>)
  set_tests_properties(symbols PROPERTIES LABELS "abi")
endif()
