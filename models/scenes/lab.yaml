# The local robot's teaching lab on Earth (seed §6.1): a table with a spoon and a cup in
# front of the robot, Earth gravity.
rhr_scene: 1
name: lab
gravity: [0, 0, -9.81]
ground: { colour: [150, 140, 130], friction: 0.8 }
robot: { at: [0, 0], yaw_deg: 0 }
static:
  - id: table
    name: teaching table
    shape: box
    size: [0.30, 0.60, 0.22]
    at: [0.30, 0, 0.11]
    colour: [120, 80, 50]
  - { id: back_wall, name: wall, shape: box, size: [0.1, 4, 2], at: [2.5, 0, 1], colour: [210, 210, 200] }
objects:
  - id: spoon
    name: spoon
    mass: 0.03
    shape: composite
    colour: [200, 200, 210]
    parts:
      - { shape: box, size: [0.10, 0.012, 0.006], at: [0, 0, 0.003] }
      - { shape: box, size: [0.035, 0.026, 0.008], at: [0.065, 0, 0.004] }
    at: [0.22, -0.09, 0.22]
    attributes: { tag: "RFID:0451", colour: silver, shape: spoon }
  - id: cup
    name: cup
    mass: 0.08
    shape: cylinder
    size: [0.032, 0.075]
    colour: [220, 40, 40]
    at: [0.25, 0.08, 0.2575]
    attributes: { tag: "AR:3", colour: red, shape: cup }
