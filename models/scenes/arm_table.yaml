# A table within the HOAP-3's arm reach (its hand reaches ~0.21 m from the shoulder): the
# table's top at the height of the standing robot's waist, a spoon and a cup on it, Earth
# gravity. For the manipulation tests and experiments (plugins/dls_arm, rhr experiment).
rhr_scene: 1
name: arm_table
gravity: [0, 0, -9.81]
ground: { colour: [150, 140, 130], friction: 0.8 }
robot: { at: [0, 0], yaw_deg: 0 }
static:
  - id: table
    name: teaching table
    shape: box                 # the top only, so that it reaches over the robot's toes
    size: [0.22, 0.44, 0.02]
    at: [0.17, 0, 0.29]
    colour: [120, 80, 50]
objects:
  - id: spoon
    name: spoon
    mass: 0.03
    shape: composite
    colour: [200, 200, 210]
    parts:
      - { shape: box, size: [0.10, 0.012, 0.006], at: [0, 0, 0.003] }
      - { shape: box, size: [0.035, 0.026, 0.008], at: [0.065, 0, 0.004] }
    at: [0.13, -0.13, 0.30]
    attributes: { tag: "RFID:0451", colour: silver, shape: spoon }
  - id: cup
    name: cup
    mass: 0.08
    shape: cylinder
    size: [0.032, 0.075]
    colour: [220, 40, 40]
    at: [0.14, -0.04, 0.3375]
    attributes: { tag: "AR:3", colour: red, shape: cup }
