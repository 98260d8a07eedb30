# armlab::io: length-delimited protobuf over TCP (standalone ASIO): the framed-session
# server the three programs' servers use and its blocking client counterpart. Depends on
# armlab::common (framing, errors) only; messages are taken as protobuf MessageLite. Also
# the lockstep clock (sim_clock.hpp) the three programs share in simulated time.
add_library(armlab_io src/framed_client.cpp src/framed_server.cpp src/sim_clock.cpp)
add_library(armlab::io ALIAS armlab_io)
target_include_directories(armlab_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_io PUBLIC armlab::common Threads::Threads protobuf::libprotobuf PRIVATE armlab::options)
