# The Python module's pytest suite (SCENEFLOW_BUILD_PYTHON), against the built tool and the source tree's models.
add_test(NAME python.pytest
  COMMAND ${SCENEFLOW_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.pytest PROPERTIES TIMEOUT 600 ENVIRONMENT
  "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SCENEFLOW_CLI=$<TARGET_FILE:sceneflow>;SCENEFLOW_SOURCE_DIR=${PROJECT_SOURCE_DIR};SCENEFLOW_REALDATA=${PROJECT_SOURCE_DIR}/../shared/realdata")
