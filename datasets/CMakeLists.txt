# Dataset readers and the simulator: outside the estimator, which never sees a file format.
foreach(dir readers simulator)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
