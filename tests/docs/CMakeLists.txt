# The documentation's checks (tests/docs/check_docs.py) and the generated command reference (docs/cli.md against the
# built tool's --help, scripts/cli_reference.py).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
foreach(check links modules hygiene readme)
  add_test(NAME docs.${check} COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/check_docs.py ${PROJECT_SOURCE_DIR} ${check})
endforeach()
add_test(NAME docs.cli_reference
  COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/scripts/cli_reference.py $<TARGET_FILE:sceneflow> --check ${PROJECT_SOURCE_DIR}/docs/cli.md)
