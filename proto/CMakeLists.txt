# armlab::proto: the messages between the processes. Generated code lives in few
# translation units: only the files that speak a protocol include these headers.
add_library(armlab_proto hil.proto controller.proto camera.proto)
add_library(armlab::proto ALIAS armlab_proto)
protobuf_generate(TARGET armlab_proto LANGUAGE cpp)
target_include_directories(armlab_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Hand-written: a look at a message's wire bytes before protobuf reads them (wire_check.hpp).
target_sources(armlab_proto PRIVATE wire_check.cpp)
target_link_libraries(armlab_proto PUBLIC protobuf::libprotobuf)
