# The Python package's message modules (python/armlab/_proto): protoc --python_out from proto/
# into this folder of the build tree, BUILD/python/armlab/_proto, where the package finds them
# from a source tree (ARMLAB_BUILD=BUILD, python/armlab/_proto/__init__.py) and from where
# the python component installs them beside the package's sources (cmake/ArmlabPackaging.cmake).
set(ARMLAB_PYTHON_PROTO_DIR ${CMAKE_CURRENT_BINARY_DIR}/armlab/_proto)
set(ARMLAB_PYTHON_GENERATED "")
set(_protos "")
foreach(name IN ITEMS controller hil camera)
  list(APPEND _protos ${PROJECT_SOURCE_DIR}/proto/${name}.proto)
  list(APPEND ARMLAB_PYTHON_GENERATED ${ARMLAB_PYTHON_PROTO_DIR}/${name}_pb2.py)
endforeach()
add_custom_command(
  OUTPUT ${ARMLAB_PYTHON_GENERATED}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${ARMLAB_PYTHON_PROTO_DIR}
  COMMAND ${Protobuf_PROTOC_EXECUTABLE} --python_out=${ARMLAB_PYTHON_PROTO_DIR}
          -I ${PROJECT_SOURCE_DIR}/proto ${_protos}
  DEPENDS ${_protos}
  COMMENT "Generating the Python message modules of proto/ (python/armlab/_proto)"
  VERBATIM)
add_custom_target(armlab_python ALL DEPENDS ${ARMLAB_PYTHON_GENERATED})
set(ARMLAB_PYTHON_GENERATED ${ARMLAB_PYTHON_GENERATED} PARENT_SCOPE)
