# Compile options shared by src_cpp and the catkin C++ packages: C++17, warnings as errors.
# Usage: include(FruitpackCompileOptions) then fruitpack_set_compile_options(<target>).
function(fruitpack_set_compile_options target)
  target_compile_features(${target} PUBLIC cxx_std_17)
  set_target_properties(${target} PROPERTIES CXX_EXTENSIONS OFF)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Werror -Wno-deprecated-copy)
endfunction()
