# depth/: providers and worker (test_depth_worker, test_*_provider) and the depth math
# (alignment, gate, MDI, ordinal pairs). A test is built when its source exists.
foreach(t test_affine_alignment test_mde_depth_initialization test_ordinal_pair_selection)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}.cpp)
    mdevio_add_test(${t} mdevio::depth)
  endif()
endforeach()

# Providers and worker. The worker test needs the interface only (its providers are fakes).
mdevio_add_test(test_depth_worker mdevio::depth)
foreach(t test_onnx_depth_provider test_file_depth_provider test_simulated_depth_provider)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}.cpp)
    mdevio_add_test(${t} mdevio::depth_providers)
  endif()
endforeach()
