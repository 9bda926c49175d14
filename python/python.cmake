# The Python package `hydrofiber` (pure Python over the shared library, ctypes + numpy).
# Included by the top-level CMakeLists.txt. Python is optional: without an interpreter
# nothing is installed and the Python tests are not registered; without the shared
# library (-DHF_BUILD_SHARED=OFF) or with sanitizers the tests are registered and report "skipped".
#   - build tree: ${PROJECT_BINARY_DIR}/python/hydrofiber (copies + _libpath.py -> the build's library)
#   - install:    <prefix>/${HF_PYTHON_INSTALL_DIR}/hydrofiber (+ _libpath.py -> the installed library)
option(HF_BUILD_PYTHON "Install and test the Python package (needs a Python 3 interpreter)" ON)
if(NOT HF_BUILD_PYTHON)
  return()
endif()

# Prefer the system interpreter (Debian's /usr/bin/python3, whose python3-numpy the package
# uses) over another python3 earlier on PATH (pyenv, conda) when it has numpy;
# -DPython3_EXECUTABLE=... chooses explicitly.
if(NOT DEFINED Python3_EXECUTABLE AND NOT DEFINED CACHE{Python3_EXECUTABLE} AND EXISTS /usr/bin/python3)
  execute_process(COMMAND /usr/bin/python3 -c "import numpy" RESULT_VARIABLE _hf_np OUTPUT_QUIET ERROR_QUIET)
  if(_hf_np EQUAL 0)
    set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the hydrofiber package")
  endif()
endif()
find_package(Python3 3.7 COMPONENTS Interpreter)
if(NOT Python3_Interpreter_FOUND)
  message(STATUS "hydrofiber: no Python 3 interpreter: the Python package is not installed or tested")
  return()
endif()

# Where the package goes: the folder of the interpreter's sys.path under the install prefix,
# Debian's lib/python3/dist-packages first (prefix /usr), then lib/python3.X/dist-packages
# (prefix /usr/local on Debian: lib/python3/dist-packages is not on its sys.path there).
set(_hf_py_dirs lib/python3/dist-packages
    lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages
    lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages)
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import sys; print(';'.join(sys.path))"
                OUTPUT_VARIABLE _hf_syspath OUTPUT_STRIP_TRAILING_WHITESPACE)
set(_hf_py_default "")
foreach(_d IN LISTS _hf_py_dirs)
  if(NOT _hf_py_default AND "${CMAKE_INSTALL_PREFIX}/${_d}" IN_LIST _hf_syspath)
    set(_hf_py_default ${_d})
  endif()
endforeach()
if(NOT _hf_py_default)
  set(_hf_py_default lib/python3/dist-packages)
  message(STATUS "hydrofiber: ${CMAKE_INSTALL_PREFIX}/${_hf_py_default} is not on the sys.path of "
                 "${Python3_EXECUTABLE}: set PYTHONPATH to it to import the installed package")
endif()
set(HF_PYTHON_INSTALL_DIR ${_hf_py_default} CACHE STRING
    "Folder (relative to the install prefix, or absolute) of the Python package hydrofiber")
message(STATUS "hydrofiber: Python package for ${Python3_EXECUTABLE} (${Python3_VERSION}) "
               "into <prefix>/${HF_PYTHON_INSTALL_DIR}")

set(_hf_py_src ${CMAKE_CURRENT_LIST_DIR}/hydrofiber)
file(GLOB _hf_py_files CONFIGURE_DEPENDS RELATIVE ${_hf_py_src} ${_hf_py_src}/*.py)
set(_hf_py_build ${PROJECT_BINARY_DIR}/python/hydrofiber)
foreach(_f IN LISTS _hf_py_files)
  configure_file(${_hf_py_src}/${_f} ${_hf_py_build}/${_f} COPYONLY)
endforeach()
list(TRANSFORM _hf_py_files PREPEND ${_hf_py_src}/)
install(FILES ${_hf_py_files} DESTINATION ${HF_PYTHON_INSTALL_DIR}/hydrofiber)

# The install folder DIR as _libpath.py records it: relative to the installed package
# folder when both are relative to the prefix, else absolute.
function(_hf_py_path_from_package out dir)
  set(_pkg ${HF_PYTHON_INSTALL_DIR}/hydrofiber)
  if(IS_ABSOLUTE "${_pkg}" OR IS_ABSOLUTE "${dir}")
    if(NOT IS_ABSOLUTE "${dir}")
      set(dir ${CMAKE_INSTALL_PREFIX}/${dir})
    endif()
    set(${out} "${dir}" PARENT_SCOPE)
  else()
    file(RELATIVE_PATH _rel /x/${_pkg} /x/${dir})
    string(REGEX REPLACE "/$" "" _rel "${_rel}")
    set(${out} "${_rel}" PARENT_SCOPE)
  endif()
endfunction()

if(HF_BUILD_SHARED)
  # build tree: absolute paths into the build and the source
  set(HF_PY_WHAT "built")
  set(HF_PY_LIBRARY "$<TARGET_FILE:hydrofiber>")
  set(HF_PY_SCENES "${PROJECT_SOURCE_DIR}/examples/scenes")
  configure_file(${CMAKE_CURRENT_LIST_DIR}/_libpath.py.in ${PROJECT_BINARY_DIR}/python/_libpath.build.in @ONLY)
  file(GENERATE OUTPUT ${_hf_py_build}/_libpath.py INPUT ${PROJECT_BINARY_DIR}/python/_libpath.build.in)
  # install: relative to the package folder, so that `cmake --install --prefix P` works for any P
  set(HF_PY_WHAT "installed")
  set(_hf_pkg ${HF_PYTHON_INSTALL_DIR}/hydrofiber)
  _hf_py_path_from_package(_hf_libdir ${CMAKE_INSTALL_LIBDIR})
  set(HF_PY_LIBRARY "${_hf_libdir}/$<TARGET_SONAME_FILE_NAME:hydrofiber>")
  _hf_py_path_from_package(HF_PY_SCENES ${CMAKE_INSTALL_DATADIR}/hydrofiber/scenes)
  configure_file(${CMAKE_CURRENT_LIST_DIR}/_libpath.py.in ${PROJECT_BINARY_DIR}/python/_libpath.install.in @ONLY)
  file(GENERATE OUTPUT ${PROJECT_BINARY_DIR}/python/install/_libpath.py
       INPUT ${PROJECT_BINARY_DIR}/python/_libpath.install.in)
  install(FILES ${PROJECT_BINARY_DIR}/python/install/_libpath.py DESTINATION ${_hf_pkg})
endif()

# ---- tests: one ctest per test file; run.py reports "skipped" (77) without numpy or pytest ----
if(HF_BUILD_TESTS AND NOT HF_BUILD_FUZZERS)
  file(GLOB _hf_py_tests CONFIGURE_DEPENDS RELATIVE ${CMAKE_CURRENT_LIST_DIR}/tests
       ${CMAKE_CURRENT_LIST_DIR}/tests/test_*.py)
  foreach(_t IN LISTS _hf_py_tests)
    string(REGEX REPLACE "^test_(.*)\\.py$" "python_\\1" _name ${_t})
    if(HF_BUILD_SHARED AND NOT HF_SANITIZE)
      add_test(NAME ${_name} COMMAND ${Python3_EXECUTABLE} -B ${CMAKE_CURRENT_LIST_DIR}/tests/run.py
               ${CMAKE_CURRENT_LIST_DIR}/tests/${_t})
      set_tests_properties(${_name} PROPERTIES ENVIRONMENT
        "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYTHONDONTWRITEBYTECODE=1;OPENBLAS_NUM_THREADS=1;HF_CLI=$<TARGET_FILE:hydrofiber_cli>;HF_BUILD_DIR=${PROJECT_BINARY_DIR};HF_CMAKE=${CMAKE_COMMAND}")
      set_tests_properties(${_name} PROPERTIES ENVIRONMENT_MODIFICATION "HYDROFIBER_LIBRARY=unset:")
    else()  # a sanitized library cannot be loaded into an interpreter built without the runtime
      add_test(NAME ${_name} COMMAND sh -c "echo 'skipped: no shared library without sanitizers (HF_BUILD_SHARED=OFF or HF_SANITIZE set); the Python package needs libhydrofiber.so'; exit 77")
    endif()
    set_tests_properties(${_name} PROPERTIES LABELS "python;bindings" SKIP_RETURN_CODE 77)
  endforeach()
endif()
