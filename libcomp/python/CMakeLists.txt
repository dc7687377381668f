# The Python module: `import comp` (docs/python.md). The compiled part is comp._comp; the
# package folder comp/ (the pure-Python layer, the type stub) is laid out in
# <build>/python/comp so that `PYTHONPATH=build/python python3 -c "import comp"` works
# from the build tree, and installed into the interpreter's dist-packages under the prefix.
file(GLOB COMP_PYTHON_SOURCES CONFIGURE_DEPENDS *.cpp)
# NO_EXTRAS: no LTO (the work is in libcomp, which is not built with it) and no strip.
pybind11_add_module(comp_python MODULE NO_EXTRAS ${COMP_PYTHON_SOURCES})
target_link_libraries(comp_python PRIVATE comp comp_raster comp_expressions TBB::tbb)
target_compile_definitions(comp_python PRIVATE COMP_VERSION="${PROJECT_VERSION}")
set(COMP_PYTHON_PACKAGE_DIR ${PROJECT_BINARY_DIR}/python/comp)
set_target_properties(comp_python PROPERTIES OUTPUT_NAME _comp
  LIBRARY_OUTPUT_DIRECTORY ${COMP_PYTHON_PACKAGE_DIR})
add_dependencies(comp_python comp_oiio)  # loaded at run time by libcomp (other formats than EXR)

set(COMP_PYTHON_FILES comp/__init__.py comp/__init__.pyi comp/py.typed)
foreach(f ${COMP_PYTHON_FILES})
  configure_file(${f} ${PROJECT_BINARY_DIR}/python/${f} COPYONLY)
endforeach()

# Installed beside the interpreter's other modules under the prefix: with the default
# prefix /usr/local that is /usr/local/lib/python3.X/dist-packages, which Debian's python3
# searches; under any other prefix, add that folder to PYTHONPATH.
set(COMP_PYTHON_INSTALL_DIR "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages"
  CACHE STRING "Where `cmake --install` puts the comp package, relative to the prefix")
file(RELATIVE_PATH COMP_PYTHON_TO_LIBDIR /prefix/${COMP_PYTHON_INSTALL_DIR}/comp /prefix/${CMAKE_INSTALL_LIBDIR})
set_target_properties(comp_python PROPERTIES INSTALL_RPATH "$ORIGIN/${COMP_PYTHON_TO_LIBDIR}")
install(TARGETS comp_python LIBRARY DESTINATION ${COMP_PYTHON_INSTALL_DIR}/comp)
install(FILES ${COMP_PYTHON_FILES} DESTINATION ${COMP_PYTHON_INSTALL_DIR}/comp)
