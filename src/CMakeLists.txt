# One library per module; data flows one way (see docs/architecture.md):
#   core <- io <- data <- sim;  core <- registration <- infer, train, eval        ops <- nn <- losses, metrics <- train <- report, viz
foreach(module core io data registration sim ops nn losses metrics infer eval train viz report)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt")
    add_subdirectory(${module})
  endif()
endforeach()
