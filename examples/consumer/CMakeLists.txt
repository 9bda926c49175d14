# An out-of-tree program that uses an installed libhydrofiber through its CMake
# package: cmake -S examples/consumer -B b -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.18)
project(hydrofiber_consumer C)
find_package(hydrofiber 0.3 REQUIRED)
add_executable(consumer main.c)
target_link_libraries(consumer PRIVATE hydrofiber::hydrofiber)
if(TARGET hydrofiber::hydrofiber_static)
  add_executable(consumer_static main.c)
  target_link_libraries(consumer_static PRIVATE hydrofiber::hydrofiber_static)
endif()
