# `cmake --install`: headers, the module libraries with exported targets (sceneflow::<module> and the umbrella
# sceneflow::sceneflow), sceneflowConfig.cmake + version file for find_package(sceneflow), the CLI, the four shipped
# models, the shipped configs and the viewer's code (three.js from node_modules when scripts/setup.sh has installed it).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(SCENEFLOW_INSTALL_CMAKEDIR "${CMAKE_INSTALL_LIBDIR}/cmake/sceneflow" CACHE STRING
  "Where sceneflowConfig.cmake is installed, relative to the prefix")

set(sceneflow_installed_targets)
foreach(module core io data registration sim ops nn losses metrics infer eval train viz report)
  if(TARGET sceneflow_${module})
    set_target_properties(sceneflow_${module} PROPERTIES EXPORT_NAME ${module})
    list(APPEND sceneflow_installed_targets sceneflow_${module})
  endif()
endforeach()
# The ops objects behind sceneflow::ops (linked whole-archive, see src/ops/CMakeLists.txt).
set_target_properties(sceneflow_ops_archive PROPERTIES EXPORT_NAME ops_archive)
list(APPEND sceneflow_installed_targets sceneflow_ops_archive)

# Every module at once: target_link_libraries(app PRIVATE sceneflow::sceneflow).
add_library(sceneflow_all INTERFACE)
add_library(sceneflow::sceneflow ALIAS sceneflow_all)
set_target_properties(sceneflow_all PROPERTIES EXPORT_NAME sceneflow)
list(REMOVE_ITEM sceneflow_installed_targets sceneflow_ops_archive)
target_link_libraries(sceneflow_all INTERFACE ${sceneflow_installed_targets})
list(APPEND sceneflow_installed_targets sceneflow_ops_archive sceneflow_all)

install(TARGETS ${sceneflow_installed_targets} EXPORT sceneflowTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT sceneflowTargets NAMESPACE sceneflow:: DESTINATION ${SCENEFLOW_INSTALL_CMAKEDIR})

configure_package_config_file(cmake/sceneflowConfig.cmake.in "${PROJECT_BINARY_DIR}/sceneflowConfig.cmake"
  INSTALL_DESTINATION ${SCENEFLOW_INSTALL_CMAKEDIR})
# 0.x: a minor version may change the API.
write_basic_package_version_file("${PROJECT_BINARY_DIR}/sceneflowConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES "${PROJECT_BINARY_DIR}/sceneflowConfig.cmake" "${PROJECT_BINARY_DIR}/sceneflowConfigVersion.cmake"
  DESTINATION ${SCENEFLOW_INSTALL_CMAKEDIR})

install(TARGETS sceneflow RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES models/flownet3d-flying-small.pt models/flownet3d-kitti-residual-gate.pt
              models/flownet3d-kitti-residual-label-free.pt models/flownet3d-kitti-raw-label-free.pt DESTINATION ${CMAKE_INSTALL_DATADIR}/sceneflow/models)
# The shipped configs, found by `reproduce --profile NAME` from any working directory (<prefix>/share/sceneflow).
install(DIRECTORY configs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/sceneflow/configs FILES_MATCHING PATTERN "*.json")
# The viewer as `sceneflow view` looks for it next to an installed executable (<prefix>/share/sceneflow/viewer).
set(sceneflow_viewer_dir ${CMAKE_INSTALL_DATADIR}/sceneflow/viewer)
install(FILES viewer/viewer.html viewer/viewer.js DESTINATION ${sceneflow_viewer_dir})
install(FILES node_modules/three/build/three.module.min.js node_modules/three/examples/jsm/controls/OrbitControls.js
  node_modules/three/LICENSE DESTINATION ${sceneflow_viewer_dir}/three OPTIONAL)
