# `import sceneflow` (SCENEFLOW_BUILD_PYTHON): the extension module sceneflow/_sceneflow beside the package's Python
# files in <build>/python/sceneflow, importable from the build tree with PYTHONPATH=<build>/python, and installed by
# `cmake --install` into the interpreter's site-packages under the prefix (SCENEFLOW_PYTHON_INSTALL_DIR).
#
# The interpreter is Debian's /usr/bin/python3 unless Python3_EXECUTABLE names another: its site-packages hold the
# python3-numpy, python3-pybind11 and python3-pytest that scripts/setup.sh installs.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG REQUIRED)
# The interpreter the module is built for, for the tests (tests/python).
set(SCENEFLOW_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} CACHE INTERNAL "the interpreter of the Python module")

set(sceneflow_python_dir ${PROJECT_BINARY_DIR}/python/sceneflow)
pybind11_add_module(sceneflow_python MODULE src/module.cpp)
sceneflow_target_defaults(sceneflow_python)
set_target_properties(sceneflow_python PROPERTIES OUTPUT_NAME _sceneflow LIBRARY_OUTPUT_DIRECTORY ${sceneflow_python_dir})
target_link_libraries(sceneflow_python PRIVATE sceneflow::infer sceneflow::eval sceneflow::io sceneflow::registration
  sceneflow::metrics sceneflow::nn sceneflow::data sceneflow::core torch)

# The package's Python files travel with the extension, in the build tree as in the installed copy.
set(sceneflow_python_files __init__.py __init__.pyi py.typed)
foreach(file ${sceneflow_python_files})
  add_custom_command(TARGET sceneflow_python POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/sceneflow/${file} ${sceneflow_python_dir}/${file})
endforeach()

# site-packages relative to the interpreter's prefix (Debian: lib/python3/dist-packages), under CMAKE_INSTALL_PREFIX.
execute_process(COMMAND ${Python3_EXECUTABLE} -c "import sys; print(sys.prefix)" OUTPUT_VARIABLE python_prefix
  OUTPUT_STRIP_TRAILING_WHITESPACE)
file(RELATIVE_PATH python_site ${python_prefix} ${Python3_SITEARCH})
set(SCENEFLOW_PYTHON_INSTALL_DIR ${python_site} CACHE STRING "Where the Python package is installed, relative to the prefix")
install(TARGETS sceneflow_python LIBRARY DESTINATION ${SCENEFLOW_PYTHON_INSTALL_DIR}/sceneflow)
foreach(file ${sceneflow_python_files})
  install(FILES sceneflow/${file} DESTINATION ${SCENEFLOW_PYTHON_INSTALL_DIR}/sceneflow)
endforeach()
