# walk: the HOAP-3 walks on the Moon (issue 12). The simbody plant in the Moon scene, the
# lipm_walk walker (ZMP preview control of the cart-table model, gravity measured by the
# IMU, the craters' keep-out map), and a scripted operator that walks, turns and goes to a
# point.
#
#   rhr run config/examples/walk.yaml --report walk-report.json
rhr: 1
name: walk
clock: { mode: simulated, step_s: 0.001 }

links:
  earth_moon: { plugin: inproc }

roles:
  robot:
    kind: robot
    components:
      plant: { plugin: simbody, params: { scene: ../../models/scenes/moon.yaml } }
      # The craters of the corridor as keep-out areas: GOTO walks around them.
      locomotion: { plugin: lipm_walk, params: { map: ../../models/scenes/moon-map.yaml } }
    serves: { rcp: earth_moon }

  operator:
    kind: operator
    connects: { rcp: earth_moon }
    components:
      console:
        plugin: scripted_operator
        params:
          reply_timeout_s: 120
          script:
            - CONNECT operator
            - CONTROL BEGIN
            - MOVE WALKING FORWARD 10 STEPS
            - MOVE TURNING LEFT 90 DEGREES
            - MOVE TURNING RIGHT 90 DEGREES
            - GOTO 0.9 0.0
            - QUERY POSITION
            - CONTROL END
            - DISCONNECT
