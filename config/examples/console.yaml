# console: the operator's console in a browser (issue 15). A HOAP-3 on the simbody Moon
# (walking with lipm_walk, seeing with colour_blobs against the store's objects) serves RCP
# on 127.0.0.1:7400 with the demo users of users.yaml and streams its head cameras on
# 127.0.0.1:7401; the operator's web_console serves the page on http://127.0.0.1:8080.
#
#   mkdir -p var && rhr store import --url sqlite:var/console-moon.sqlite --in config/examples/moon-store.yaml
#   rhr run config/examples/console.yaml          # then open http://127.0.0.1:8080
#
# Log in as demo / moonwalk, press Take control. The delay control's presets are the Moon
# (1.3 s one way) and Mars (3 to 22 min).
rhr: 1
name: console
clock: { mode: wall, step_s: 0.001 }

# The catalogue perception looks for (the antenna, the spoon, the cup) and the antenna's
# reach skill: `rhr store import` above fills it.
store: { plugin: sqlite, params: { path: ../../var/console-moon.sqlite } }

links:
  earth_moon:
    plugin: tcp
    address: 127.0.0.1:7400
    params: { framing: line, max_message_bytes: 4096 }
  earth_moon_video:
    plugin: tcp
    address: 127.0.0.1:7401

roles:
  robot:
    kind: robot
    components:
      plant: { plugin: simbody, params: { scene: ../../models/scenes/moon.yaml } }
      locomotion: { plugin: lipm_walk }
      perception: { plugin: colour_blobs, rate_hz: 10 }
    serves: { rcp: earth_moon, video: earth_moon_video, users: users.yaml }

  operator:
    kind: operator
    connects: { rcp: earth_moon, video: earth_moon_video }
    components:
      console:
        plugin: web_console
        params:
          address: 127.0.0.1
          port: 8080
          video_rate_hz: 10
          video_encoding: jpeg
          video_quality: 75
          # The Moon scene's craters, drawn on the map as keep-out areas: X Y RADIUS (m).
          keep_out: ["3.2 0.45 0.30", "5.6 -0.40 0.40", "8.1 0.35 0.35"]
