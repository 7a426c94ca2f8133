# hello: the smallest complete rhr graph. A HOAP-3 on the kinematic plant serves RCP over
# an in-process link; a scripted operator connects, takes control, looks around and asks
# where the robot is and what its encoders read.
#
#   rhr run config/examples/hello.yaml
rhr: 1
name: hello
clock: { mode: simulated, step_s: 0.001 }

links:
  earth_robot: { plugin: inproc }

roles:
  robot:
    kind: robot
    components:
      plant: { plugin: kinematic }   # the HOAP-3 model from the model path
    serves: { rcp: earth_robot }

  operator:
    kind: operator
    connects: { rcp: earth_robot }
    components:
      console:
        plugin: scripted_operator
        params:
          transcript: hello-transcript.txt
          script:
            - CONNECT operator
            - CONTROL BEGIN
            - MOVE HEAD LEFT 30 DEGREES
            - MOVE HEAD UP 10 DEGREES
            - QUERY POSITION
            - QUERY SENSOR [encoders]
            - MOVE WALKING FORWARD 3 STEPS
            - CONTROL END
            - DISCONNECT
