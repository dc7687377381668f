# The Python module's tests (unittest, the standard library's): one CTest test per
# test_*.py, run by the interpreter the module was built for, with the module found in the
# build tree and the comp command (the C++ reference of the bit-identity tests) beside it.
file(GLOB COMP_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(test ${COMP_PYTHON_TESTS})
  get_filename_component(name ${test} NAME_WE)
  add_test(NAME Python.${name} COMMAND ${Python3_EXECUTABLE} -m unittest -v ${name}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(Python.${name} PROPERTIES ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;COMP_EXE=$<TARGET_FILE:comp_cli>;COMP_BINARY_DIR=${PROJECT_BINARY_DIR};CMAKE_COMMAND=${CMAKE_COMMAND};OCIO=;PYTHONDONTWRITEBYTECODE=1")
endforeach()
