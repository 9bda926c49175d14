# Example programs: they use only the public API (#include <hydrofiber.h>) and
# link the library as an outside program would.
foreach(ex paper_scenes single_fiber)
  add_executable(example_${ex} c/${ex}.c)
  set_target_properties(example_${ex} PROPERTIES C_EXTENSIONS OFF)
  target_compile_features(example_${ex} PRIVATE c_std_11)
  target_link_libraries(example_${ex} PRIVATE hydrofiber::hydrofiber hf_build_flags m)
endforeach()
