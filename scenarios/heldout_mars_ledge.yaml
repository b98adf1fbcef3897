# Held-out cliff (for `cliffbot eval --scenarios`): no training config uses it.
# A wide Mars cliff whose face steepens into a ledge: anchors 5-7 m apart (training: 3-5 m),
# a 45-55 deg upper face that becomes 22 deg steeper at x = 2 m (the randomised slope shifts
# both segments), Mars gravity (3.71 m/s^2), 2-3 waypoints down to 5 m.
preset: default
name: heldout_mars_ledge
description: "Held out: wide Mars cliff (5-7 m), 45-55 deg face steepening by 22 deg at x = 2 m"
figure: "held out"
gravity: mars
slope: [[0.0, 50.0], [2.0, 72.0]]
width: 6.0
length: 6.5
start: [0.8, 3.0]
waypoints: [[3.0, 3.0]]
time_limit_s: 90.0  # 2-3 waypoints down to 5 m (training: 60 s)
randomize:
  slope_deg: [45.0, 55.0]
  width: [5.0, 7.0]
  waypoints: [2, 3]
  waypoint_x: [1.5, 5.0]
