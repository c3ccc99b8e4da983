# Tutorial 3 (docs/tutorials/write_scenario.md): a slow truck ahead of the
# ego on a curving two-lane road. Per seed: how far ahead the truck starts
# and how fast it drives.
name: slow_truck
description: A slow truck ahead in the ego lane on a left bend; 12 s.
ts: 0.1
steps: 120
safety_radius: auto          # ego half-diagonal + truck half-diagonal
observation_noise_std: 0.05  # [m] on observed positions
ego:
  start: [1.75, 0.0]
  heading_deg: 90
  speed: 5.0
  reference:
    speed: 5.0
    spacing: 0.5
    route:
      - straight: 30
      - arc: {radius: 60, angle_deg: 30}
      - straight: 40
road:
  lateral_limits: [-0.825, 4.325]   # the opposing lane is usable
  lines:
    - [[0.0, -10], [0.0, 30]]
    - [[3.5, -10], [3.5, 30]]
agents:
  - name: truck
    kind: car
    length: 8.0
    width: 2.5
    start: [1.75, 0.0]
    heading_deg: 90
    route:
      - straight: 30
      - arc: {radius: 60, angle_deg: 30}
      - straight: 60
    start_offset: {uniform: [18.0, 24.0]}
    speed: {uniform: [2.0, 2.5]}
    speed_noise: {std: 0.1, tau: 2.0}
