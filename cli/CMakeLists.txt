# The `comp` command.
file(GLOB COMP_CLI_SOURCES CONFIGURE_DEPENDS *.cpp)
if(COMP_CLI_SOURCES)
  add_executable(comp_cli ${COMP_CLI_SOURCES})
  set_target_properties(comp_cli PROPERTIES OUTPUT_NAME comp RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_link_libraries(comp_cli PRIVATE comp comp_expressions CLI11::CLI11 TBB::tbb)
  add_dependencies(comp_cli comp_oiio)  # loaded at run time by libcomp
  install(TARGETS comp_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
