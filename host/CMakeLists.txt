# armlab-host, the lab PC's side, in rooms: one folder and one library each, used in this
# order only (docs/design.md, scripts/check-layout):
#   clients  the clients of armlab-controller and of armlab-hil's control port, the host clock
#   motion   inverse kinematics, planning, pick and place, the teach file       (clients)
#   vision   frame sources, calibration, block detection                        (none)
#   score    contest scoring from the twin's truth                               (none)
#   task     world model, contest plans, the cell, the sequencer, click          (clients motion vision score)
#   ops      the operations the CLI and the station share, each once: the arm session, move,
#            teach, repeat, pick, place, click, contest                         (task and below)
#   station  the control station: HTTP API, views, jobs, the page               (ops and below)
#   cli      the armlab-host command line and its output                        (every room)
find_package(nlohmann_json REQUIRED)
foreach(_room clients motion vision score task ops station cli)
  add_subdirectory(${_room})
endforeach()
