# One library per module. Dependencies run one way (docs/architecture.md, "Modules and their dependencies"):
#   core, ops: none         io, data, metrics, registration: core    losses: core (ops)    sim, viz: core (io)
#   nn: ops, io             infer: registration, losses, nn, data    train: registration, sim, losses, nn, data, metrics
#   eval: infer, registration, metrics, nn, data (sim)               report: train, eval, sim, infer, nn, viz, io
foreach(module core io data registration sim ops nn losses metrics infer eval train viz report)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt")
    add_subdirectory(${module})
  endif()
endforeach()
