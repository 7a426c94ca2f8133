# fleet: ten HOAP-3 robots on the Moon and one teacher in the lab sharing one store
# (issue 14 §4). The operator drives moon01 and asks it to use the spoon; it has no skill,
# so it files a request in the store; the teacher teaches once, and every robot of the
# fleet is told of the new skill by the store, downloads it, checks it and acknowledges it.
# Each role runs in its own process, on tcp links on loopback and a PostgreSQL store:
#
#   for r in moon01 ... moon10 teacher operator; do
#     rhr run config/examples/fleet.yaml --role $r \
#       --set store.params.url=postgresql://USER@127.0.0.1:5432/rhr &
#   done
#
# The robots stand on the kinematic plant (the fleet's point is the store, not walking) and
# on the wall clock, so that ten idle processes share two cores; the teacher's lab is the
# Simbody one on a simulated clock of its own (--set clock.mode=simulated for its
# process). tests/mission/fleet_test.cpp runs it.
rhr: 1
name: fleet
seed: 11
clock: { mode: wall, step_s: 0.01 }
store: { plugin: postgres, params: { url: "postgresql://rhr@127.0.0.1:5432/rhr" } }

links:
  moon01_rcp: { plugin: tcp, address: "127.0.0.1:7311", delay: { one_way_s: 1.3 } }
  moon02_rcp: { plugin: tcp, address: "127.0.0.1:7312", delay: { one_way_s: 1.3 } }
  moon03_rcp: { plugin: tcp, address: "127.0.0.1:7313", delay: { one_way_s: 1.3 } }
  moon04_rcp: { plugin: tcp, address: "127.0.0.1:7314", delay: { one_way_s: 1.3 } }
  moon05_rcp: { plugin: tcp, address: "127.0.0.1:7315", delay: { one_way_s: 1.3 } }
  moon06_rcp: { plugin: tcp, address: "127.0.0.1:7316", delay: { one_way_s: 1.3 } }
  moon07_rcp: { plugin: tcp, address: "127.0.0.1:7317", delay: { one_way_s: 1.3 } }
  moon08_rcp: { plugin: tcp, address: "127.0.0.1:7318", delay: { one_way_s: 1.3 } }
  moon09_rcp: { plugin: tcp, address: "127.0.0.1:7319", delay: { one_way_s: 1.3 } }
  moon10_rcp: { plugin: tcp, address: "127.0.0.1:7320", delay: { one_way_s: 1.3 } }

roles:
  moon01:
    kind: robot
    components:
      plant: { plugin: kinematic }
      learner: { plugin: seds_gmm }
    serves: { rcp: moon01_rcp }
  moon02:
    kind: robot
    components:
      plant: { plugin: kinematic }
      learner: { plugin: seds_gmm }
    serves: { rcp: moon02_rcp }
  moon03:
    kind: robot
    components:
      plant: { plugin: kinematic }
      learner: { plugin: seds_gmm }
    serves: { rcp: moon03_rcp }
  moon04:
    kind: robot
    components:
      plant: { plugin: kinematic }
      learner: { plugin: seds_gmm }
    serves: { rcp: moon04_rcp }
  moon05:
    kind: robot
    components:
      plant: { plugin: kinematic }
      learner: { plugin: seds_gmm }
    serves: { rcp: moon05_rcp }
  moon06:
    kind: robot
    components:
      plant: { plugin: kinematic }
      learner: { plugin: seds_gmm }
    serves: { rcp: moon06_rcp }
  moon07:
    kind: robot
    components:
      plant: { plugin: kinematic }
      learner: { plugin: seds_gmm }
    serves: { rcp: moon07_rcp }
  moon08:
    kind: robot
    components:
      plant: { plugin: kinematic }
      learner: { plugin: seds_gmm }
    serves: { rcp: moon08_rcp }
  moon09:
    kind: robot
    components:
      plant: { plugin: kinematic }
      learner: { plugin: seds_gmm }
    serves: { rcp: moon09_rcp }
  moon10:
    kind: robot
    components:
      plant: { plugin: kinematic }
      learner: { plugin: seds_gmm }
    serves: { rcp: moon10_rcp }

  teacher:
    kind: teacher
    components:
      plant: { plugin: simbody, params: { scene: ../../models/scenes/lab.yaml } }
      demonstrator:
        plugin: scripted_teacher
        params: { task: reach-grasp-spoon, demonstrations: 4 }
      learner: { plugin: seds_gmm }

  operator:
    kind: operator
    connects: { rcp: moon01_rcp }
    components:
      console:
        plugin: scripted_operator
        params:
          reply_timeout_s: 600
          script:
            - CONNECT operator
            - CONTROL BEGIN
            - USE OBJECT(spoon) reach-grasp-spoon
            - "@within 600 @wait NOTIFY SKILL READY"
            - CONTROL END
            - DISCONNECT
