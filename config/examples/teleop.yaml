# teleop: an operator on Earth drives a robot over a real TCP link (seed §6.2.1). The robot
# (HOAP-3 on the kinematic plant) serves RCP on 127.0.0.1:7400 with users from users.yaml;
# the scripted operator logs in, takes control, looks around and asks where the robot is.
#
#   rhr run config/examples/teleop.yaml --role robot      # serve alone, for rhr rcp or nc
#   rhr rcp 127.0.0.1:7400                                 # then: CONNECT operator demo moonwalk
#   rhr run config/examples/teleop.yaml --role operator   # the scripted operator, in another shell
#   rhr run config/examples/teleop.yaml                   # both in one process
rhr: 1
name: teleop
clock: { mode: wall, step_s: 0.001 }

links:
  earth_robot:
    plugin: tcp
    address: 127.0.0.1:7400
    params: { framing: line, max_message_bytes: 4096 }
    # The Moon is 1.3 s away one way; uncomment to feel it (Mars: 180 .. 1320 s).
    # delay: { one_way_s: 1.3, jitter_s: 0.05 }

roles:
  robot:
    kind: robot
    components:
      plant: { plugin: kinematic }
    serves: { rcp: earth_robot, users: users.yaml }

  operator:
    kind: operator
    connects: { rcp: earth_robot }
    components:
      console:
        plugin: scripted_operator
        params:
          reply_timeout_s: 10
          script:
            - CONNECT operator demo moonwalk
            - CONTROL BEGIN
            - SET head_speed 60
            - MOVE HEAD LEFT 30 DEGREES
            - MOVE HEAD UP 10 DEGREES
            - QUERY PARAM command.4
            - QUERY POSITION
            - QUERY SENSOR [encoders]
            - MOVE WALKING FORWARD 3 STEPS
            - STOP
            - CONTROL END
            - DISCONNECT
