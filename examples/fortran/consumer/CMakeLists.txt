# An out-of-tree Fortran program using an installed libhydrofiber and its
# Fortran module through the CMake package:
#   cmake -S examples/fortran/consumer -B b -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.18)
project(hydrofiber_fortran_consumer C Fortran)
find_package(hydrofiber 0.3 REQUIRED)
if(NOT TARGET hydrofiber::hydrofiber_fortran)
  message(FATAL_ERROR "this libhydrofiber was installed without its Fortran module")
endif()
add_executable(s1 ../s1.f90)
target_link_libraries(s1 PRIVATE hydrofiber::hydrofiber_fortran)
