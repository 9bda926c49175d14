# An out-of-tree C++ program using an installed libhydrofiber through its CMake
# package: cmake -S examples/cpp/consumer -B b -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.18)
project(hydrofiber_cpp_consumer C CXX)
find_package(hydrofiber 0.3 REQUIRED)
add_executable(settling_pair ../settling_pair.cpp)
set_target_properties(settling_pair PROPERTIES CXX_STANDARD 17 CXX_STANDARD_REQUIRED ON CXX_EXTENSIONS OFF)
target_link_libraries(settling_pair PRIVATE hydrofiber::hydrofiber)
