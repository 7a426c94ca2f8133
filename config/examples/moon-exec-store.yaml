# The Moon scene's objects for config/examples/moon-exec.yaml (models/scenes/moon.yaml, as
# read_scene_objects gives them, with the antenna site's colour class added: perception
# needs a colour to recognise it, the executive its `role: place` to put the antenna on
# it), and a behaviour of two steps for RUN BEHAVIOUR:
#   mkdir -p var && rhr store import --url sqlite:var/moon-exec.sqlite --in config/examples/moon-exec-store.yaml
format: rhr-store-export
format_version: 1
objects:
  - id: antenna
    name: "antenna"
    attributes: {colour: "blue", part_colours: "white silver", shape: "antenna", size: "0.08 0.08 0.28", tag: "AR:7"}
    skills: []
  - id: antenna_site
    name: "the place to put the antenna"
    attributes: {colour: "yellow", role: "place", size: "0.3 0.3 0.16", tag: "AR:12"}
    skills: []
  - id: spoon
    name: "spoon"
    attributes: {colour: "silver", shape: "spoon", size: "0.026 0.1325 0.008", tag: "RFID:0451"}
    skills: []
  - id: cup
    name: "cup"
    attributes: {colour: "red", shape: "cup", size: "0.064 0.064 0.075", tag: "AR:3"}
    skills: []
behaviours:
  - name: install_antenna
    goal: "the antenna stands on its site"
    steps:
      - {object: antenna, task: goto}
      - {object: antenna, task: grab}
      - {object: antenna_site, task: goto}
      - {object: antenna, task: drop}
