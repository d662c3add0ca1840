# One example program per integration variant of the paper (docs/depth.md): mdevio_vio with the
# variant fixed.
foreach(v baseline mdi dr_mdi orc_mdi dr_orc_mdi inverse_dift metric_dift)
  add_executable(mdevio_${v} mdevio_${v}.cpp)
  target_link_libraries(mdevio_${v} PRIVATE mdevio::vio_app)
  mdevio_set_warnings(mdevio_${v})
endforeach()
