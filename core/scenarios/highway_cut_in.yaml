# Two lanes in the same direction. A car in the left lane, slightly slower
# than the ego, cuts into the ego's lane ahead. Per seed: the initial gap,
# its speed, when the lane change starts and how long it takes.
name: highway_cut_in
description: A car in the next lane cuts in ahead of the ego with random gap and time; 20 s.
ts: 0.1
steps: 200
safety_radius: auto
ego:
  start: [1.75, 0.0]
  heading_deg: 90
  speed: 10.0
  length: 4.69
  width: 1.85
  reference:
    speed: 10.0
    spacing: 1.0
    route:
      - straight: 300
road:
  lateral_limits: [-1.325, 4.325]   # 0.5 m of shoulder on the right
  lines:
    - [[3.5, -10], [3.5, 310]]
    - [[0.0, -10], [0.0, 310]]
    - [[-3.5, -10], [-3.5, 310]]
agents:
  - name: cut_in_car
    kind: car
    start: [-1.75, 0.0]
    heading_deg: 90
    route:
      - straight: {uniform: [20.0, 45.0]}
      - lane_change: {length: {uniform: [20.0, 30.0]}, offset: -3.5}
      - straight: 300
    start_offset: {uniform: [8.0, 16.0]}
    speed: {uniform: [7.5, 9.0]}
    speed_noise: {std: 0.2, tau: 2.0}
