# The paper's experiment (Sec. V-B, Fig. 3). The ego follows the centre of its
# lane northbound through a four-way intersection at about 5 m/s (waypoints
# 0.5 m apart, Ts = 0.1 s). A car ahead in the same lane drives slower (40 %
# of a 30 km/h limit, 70 % between 5 s and 10 s, as in the paper's code),
# seems to continue in its lane, then inside the intersection suddenly turns
# left (the crossing road spans y = 80..87). Per seed: where the turn
# starts, its radius, and the speed noise.
name: intersection_left_turn
description: >-
  Paper Sec. V-B: lead car slower than the ego turns left at a four-way
  intersection; 40 s at Ts = 0.1 s.
ts: 0.1
steps: 400
safety_radius: auto        # sum of both cars' half-diagonals, about 5.04 m
observation_noise_std: 0.0
ego:
  start: [1.75, 0.0]       # lane centre of the northbound lane (3.5 m wide)
  heading_deg: 90
  speed: 5.0
  length: 4.69             # Tesla Model 3, the paper's simulator car
  width: 1.85
  reference:
    speed: 5.0
    spacing: 0.5
    route:
      - straight: 260
road:
  # Lateral room for the ego's centre, relative to its lane centre (left
  # positive): the opposing lane on the left, a 1.5 m shoulder on the right,
  # less half the car's width.
  lateral_limits: [-2.325, 4.325]
  lines:
    - [[3.5, -10], [3.5, 80]]
    - [[3.5, 87], [3.5, 270]]
    - [[-3.5, -10], [-3.5, 80]]
    - [[-3.5, 87], [-3.5, 270]]
    - [[0.0, -10], [0.0, 80]]
    - [[0.0, 87], [0.0, 270]]
    - [[-60, 80], [-3.5, 80]]
    - [[3.5, 80], [60, 80]]
    - [[-60, 87], [-3.5, 87]]
    - [[3.5, 87], [60, 87]]
    - [[-60, 83.5], [-3.5, 83.5]]
    - [[3.5, 83.5], [60, 83.5]]
agents:
  - name: lead_car
    kind: car
    length: 4.69
    width: 1.85
    start: [1.75, 15.0]
    heading_deg: 90
    route:
      - straight: {uniform: [62.5, 65.5]}   # the turn starts at y = 77.5..80.5
      - arc: {radius: {uniform: [5.5, 8.5]}, angle_deg: 90}
      - straight: 100
    speed: 3.33                              # 40 % of 30 km/h
    speed_noise: {std: 0.2, tau: 2.0}
    speed_windows:
      - {from: 5.0, to: 10.0, speed: 5.83}   # 70 % of 30 km/h
    start_time: 0.0
    accel_limit: 3.0
