# What the Moon robot's store knows before the mission (config/moon.yaml): the scene's
# objects (models/scenes/moon.yaml) with their characteristic attributes, the antenna
# site's colour class (perception needs one to recognise it) and its `role: place` (the
# executive puts the antenna on it), no skills, and one behaviour. scripts/main.sh imports
# it into a fresh store:
#   rhr store import --url sqlite:out/moon-store.sqlite --in config/moon-objects.yaml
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
