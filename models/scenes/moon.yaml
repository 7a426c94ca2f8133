# The remote robot's world (seed §6.1–6.2): a corridor between cliffs on the Moon, with
# crater holes, the antenna to carry and the place to put it, and a spoon and a cup.
rhr_scene: 1
name: moon
gravity: [0, 0, -1.62]
ground:
  colour: [120, 120, 120]
  friction: 0.8
  craters:
    - { at: [3.2, 0.45], radius: 0.30, depth: 0.25 }
    - { at: [5.6, -0.40], radius: 0.40, depth: 0.30 }
    - { at: [8.1, 0.35], radius: 0.35, depth: 0.25 }
robot: { at: [0, 0], yaw_deg: 0 }
static:
  - { id: cliff_left, name: left cliff, shape: box, size: [14, 0.6, 1.6], at: [6, 1.5, 0.8], colour: [95, 92, 90] }
  - { id: cliff_right, name: right cliff, shape: box, size: [14, 0.6, 1.9], at: [6, -1.5, 0.95], colour: [90, 88, 86] }
  - { id: end_wall, name: end of the corridor, shape: box, size: [0.5, 2.4, 1.2], at: [13.2, 0, 0.6], colour: [85, 85, 85] }
  - id: rock
    name: flat rock under the antenna
    shape: box
    size: [0.20, 0.20, 0.16]
    at: [1.6, -0.25, 0.08]
    colour: [105, 100, 95]
  - id: antenna_site
    name: the place to put the antenna
    shape: box
    size: [0.30, 0.30, 0.16]
    at: [10.5, 0.0, 0.08]
    colour: [200, 180, 40]
    attributes: { tag: "AR:12", role: place }
  - id: table_rock
    name: flat rock with the spoon and the cup
    shape: box
    size: [0.40, 0.50, 0.20]
    at: [6.8, 0.6, 0.10]
    colour: [110, 104, 98]
objects:
  - id: antenna
    name: antenna
    mass: 0.12
    shape: composite
    colour: [30, 60, 220]
    parts:
      - { shape: box, size: [0.08, 0.08, 0.02], at: [0, 0, 0.01] }
      - { shape: cylinder, size: [0.010, 0.22], at: [0, 0, 0.13] }
      - { shape: sphere, size: [0.030], at: [0, 0, 0.25], colour: [230, 230, 240] }
    at: [1.6, -0.25, 0.16]
    attributes: { tag: "AR:7", colour: blue, part_colours: "white silver", shape: antenna }
  - id: spoon
    name: spoon
    mass: 0.03
    shape: composite
    colour: [200, 200, 210]
    parts:
      - { shape: box, size: [0.10, 0.012, 0.006], at: [0, 0, 0.003] }
      - { shape: box, size: [0.035, 0.026, 0.008], at: [0.065, 0, 0.004] }
    at: [6.72, 0.45, 0.20]
    rpy_deg: [0, 0, 90]
    attributes: { tag: "RFID:0451", colour: silver, shape: spoon }
  - id: cup
    name: cup
    mass: 0.08
    shape: cylinder
    size: [0.032, 0.075]
    colour: [220, 40, 40]
    at: [6.85, 0.70, 0.2375]
    attributes: { tag: "AR:3", colour: red, shape: cup }
