# moon-exec: subtasks I and II of the Moon mission (seed §6.2.3, Figure 6.13) run by the
# robot's executive (issue 14 §1): the HOAP-3 on the Moon finds the antenna with its
# cameras, walks to it, grasps it, carries it to the antenna site, puts it down there and
# walks to the cup. The store must hold the scene's objects (antenna, antenna_site, cup,
# spoon, with their colours and sizes), e.g.
#
#   mkdir -p var && rhr store import --url sqlite:var/moon-exec.sqlite --in config/examples/moon-exec-store.yaml
#   rhr run config/examples/moon-exec.yaml --report moon-exec-report.json
#
# tests/executive/moon_executive_test.cpp runs this graph (its store, scene and script
# replaced) through the runtime.
rhr: 1
name: moon_exec
clock: { mode: simulated, step_s: 0.001 }
store: { plugin: sqlite, params: { path: ../../var/moon-exec.sqlite } }

links:
  earth_moon: { plugin: inproc }

roles:
  robot:
    kind: robot
    components:
      plant: { plugin: simbody, params: { scene: ../../models/scenes/moon.yaml } }
      perception: { plugin: colour_blobs, rate_hz: 10 }
      # The fastest gait (10 cm steps); GOTO walks around the craters of the map.
      locomotion:
        plugin: lipm_walk
        params: { map: ../../models/scenes/moon-map.yaml, step_length_m: 0.1 }
      # Lift what it grasps by 8 cm: the antenna's foot clears the site's edge as it walks in.
      manipulation: { plugin: dls_arm, params: { lift_m: 0.08 } }
    serves: { rcp: earth_moon }

  operator:
    kind: operator
    connects: { rcp: earth_moon }
    components:
      console:
        plugin: scripted_operator
        params:
          reply_timeout_s: 600
          stop_on_failure: true
          script:
            - CONNECT operator
            - CONTROL BEGIN
            - GOTO OBJECT(antenna)
            - GRAB OBJECT(antenna)
            - GOTO OBJECT(antenna_site)
            - DROP OBJECT(antenna)
            - GOTO OBJECT(cup)
            - CONTROL END
            - DISCONNECT
