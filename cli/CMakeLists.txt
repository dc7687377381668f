# The `comp` command.
file(GLOB COMP_CLI_SOURCES CONFIGURE_DEPENDS *.cpp)
if(COMP_CLI_SOURCES)
  add_executable(comp_cli ${COMP_CLI_SOURCES})
  set_target_properties(comp_cli PROPERTIES OUTPUT_NAME comp RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  target_link_libraries(comp_cli PRIVATE comp comp_expressions CLI11::CLI11 TBB::tbb)
  # Where --help says the docs are (installed below by the top-level CMakeLists.txt).
  target_compile_definitions(comp_cli PRIVATE COMP_DOC_DIR="${CMAKE_INSTALL_FULL_DOCDIR}")
  add_dependencies(comp_cli comp_oiio)  # loaded at run time by libcomp
  install(TARGETS comp_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

  # The man page and the bash completion, printed by the command itself from the text of
  # --help, so they cannot drift from it.
  set(COMP_MAN_PAGE ${CMAKE_CURRENT_BINARY_DIR}/comp.1)
  set(COMP_BASH_COMPLETION ${CMAKE_CURRENT_BINARY_DIR}/comp.bash)
  add_custom_command(OUTPUT ${COMP_MAN_PAGE} ${COMP_BASH_COMPLETION}
    COMMAND sh -c "\"$1\" --man > \"$2\" && \"$1\" --bash-completion > \"$3\"" sh
            $<TARGET_FILE:comp_cli> ${COMP_MAN_PAGE} ${COMP_BASH_COMPLETION}
    DEPENDS comp_cli VERBATIM)
  add_custom_target(comp_man ALL DEPENDS ${COMP_MAN_PAGE} ${COMP_BASH_COMPLETION})
  install(FILES ${COMP_MAN_PAGE} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
  install(FILES ${COMP_BASH_COMPLETION} DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
    RENAME comp)
endif()
