# The Moon mission, the main job (seed §6.2.1–6.2.3, Figure 6.13): an operator on Earth
# drives a HOAP-3 on the Moon over a link with the Moon's delay. The robot carries the
# antenna to its site (subtask I), walks to the cup (II), and is asked to use the spoon
# (III): it has no skill for it, so it asks the store's teachers; the teacher role shows
# the task on its own HOAP-3 in the lab, learns it (SEDS), checks it and uploads it; the
# Moon robot checks the new skill and says SKILL READY, and the operator uses it.
#
#   ./scripts/main.sh        (a fresh store, then this graph; out/moon-report.{json,html})
#
# One process per role, on tcp links and a PostgreSQL store, from the same file (README.md,
# "One process per role"):
#   rhr run config/moon.yaml --role robot --set links.earth_moon.plugin=tcp \
#     --set links.earth_moon.address=127.0.0.1:7301 --set store.plugin=postgres \
#     --set store.params="{ url: 'postgresql://...' }"
rhr: 1
name: moon
seed: 7
clock: { mode: simulated, step_s: 0.001 }
store: { plugin: sqlite, params: { path: ../out/moon-store.sqlite } }

links:
  # Earth to Moon: 1.3 s one way, some jitter (seed §3.3.1).
  earth_moon: { plugin: inproc, delay: { one_way_s: 1.3, jitter_s: 0.05 } }

report:
  map: ../models/scenes/moon-map.yaml
  subtasks:
    # Each judged by its commands and by the plant's ground truth at the end.
    - name: "I: the antenna to its site"
      from: GOTO OBJECT(antenna)
      to: DROP OBJECT(antenna)
      on: [antenna, antenna_site]
    - { name: "II: to the cup", from: GOTO OBJECT(cup) }
    # The first USE finds no skill (452, SKILL REQUIRED); the teacher teaches; the second
    # USE reproduces the downloaded skill, which reaches and grasps the spoon.
    - { name: "III: use the spoon", from: USE OBJECT(spoon), allow: [452], lifted: spoon }

roles:
  robot:
    kind: robot
    components:
      plant: { plugin: simbody, params: { scene: ../models/scenes/moon.yaml } }
      perception: { plugin: colour_blobs, rate_hz: 10 }
      # The fastest gait (10 cm steps); GOTO walks around the craters of the map.
      locomotion:
        plugin: lipm_walk
        params: { map: ../models/scenes/moon-map.yaml, step_length_m: 0.1 }
      manipulation: { plugin: dls_arm }
      learner: { plugin: seds_gmm }
    serves: { rcp: earth_moon }

  teacher:
    kind: teacher
    components:
      plant: { plugin: simbody, params: { scene: ../models/scenes/lab.yaml } }
      demonstrator:
        plugin: scripted_teacher
        params: { task: reach-grasp-spoon, demonstrations: 5 }
      learner: { plugin: seds_gmm }
      manipulation: { plugin: dls_arm }

  operator:
    kind: operator
    connects: { rcp: earth_moon }
    components:
      console:
        plugin: scripted_operator
        params:
          transcript: ../out/moon-transcript.txt
          reply_timeout_s: 900
          strategies: [reach-grasp-spoon]
          script:
            - CONNECT operator
            - CONTROL BEGIN
            - GOTO OBJECT(antenna)
            - GRAB OBJECT(antenna)
            - GOTO OBJECT(antenna_site)
            - DROP OBJECT(antenna)
            - GOTO OBJECT(cup)
            - USE OBJECT(spoon) reach-grasp-spoon
            - "@within 900 @wait NOTIFY SKILL READY"
            - USE OBJECT(spoon)
            - CONTROL END
            - DISCONNECT
