# The expression language: lexer, parser, diagnostics, lowering to libcomp's Graph.
file(GLOB COMP_EXPR_SOURCES CONFIGURE_DEPENDS src/*.cpp)
if(COMP_EXPR_SOURCES)
  add_library(comp_expressions SHARED ${COMP_EXPR_SOURCES})
  add_library(comp::expressions ALIAS comp_expressions)
  target_include_directories(comp_expressions
    PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(comp_expressions PUBLIC comp PRIVATE comp_raster)  # render() calls
  # Installed as comp::expressions, the same name as the alias inside this build.
  set_target_properties(comp_expressions PROPERTIES EXPORT_NAME expressions
    VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
  install(TARGETS comp_expressions EXPORT compTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(DIRECTORY include/comp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endif()
