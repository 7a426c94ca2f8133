# The teaching tests' table (tests/teaching): models/scenes/arm_table.yaml with the spoon
# moved to where the standing HOAP-3 both reaches it with its right hand and sees it with
# its head turned down (`MOVE HEAD DOWN 45 DEGREES`), and the cup out of its way. Both the
# lab robot (teacher) and the remote robot stand at this table.
rhr_scene: 1
name: teach_table
gravity: [0, 0, -9.81]
ground: { colour: [150, 140, 130], friction: 0.8 }
robot: { at: [0, 0], yaw_deg: 0 }
static:
  - id: table
    name: teaching table
    shape: box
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
    at: [0.15, -0.06, 0.30]
    attributes: { tag: "RFID:0451", colour: silver, shape: spoon }
  - id: cup
    name: cup
    mass: 0.08
    shape: cylinder
    size: [0.032, 0.075]
    colour: [220, 40, 40]
    at: [0.16, 0.12, 0.3375]
    attributes: { tag: "AR:3", colour: red, shape: cup }
