# armlab::host_clients: the clients of armlab-controller (TCP, protobuf, the HMAC handshake)
# and of armlab-hil's control interface, the host clock (monotonic or the twin's lockstep
# clock), a servo's streamed health in words and which servo a name or ID means.
add_library(armlab_host_clients src/controller_client.cpp src/hil_client.cpp src/host_clock.cpp
            src/servo_health.cpp src/servo_select.cpp)
add_library(armlab::host_clients ALIAS armlab_host_clients)
target_include_directories(armlab_host_clients PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(armlab_host_clients PUBLIC armlab::common armlab::proto
                      PRIVATE armlab::options armlab::io armlab::auth spdlog::spdlog Threads::Threads)
