# The keep-out map of moon.yaml's corridor, as known from orbit (lipm_walk's `map`): its
# three craters, in the robot's odometry frame. The odometry frame starts at the middle of
# the feet, which moon.yaml's robot (at the origin, facing +x) has 0.021 m behind its
# base: so each crater is 0.021 m further along x here than in the scene.
rhr_keepout_map: 1
frame: odometry
circles:
  - { name: first crater, at: [3.221, 0.45], radius: 0.30 }
  - { name: second crater, at: [5.621, -0.40], radius: 0.40 }
  - { name: third crater, at: [8.121, 0.35], radius: 0.35 }
