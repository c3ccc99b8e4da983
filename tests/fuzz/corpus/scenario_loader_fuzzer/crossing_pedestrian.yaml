# A pedestrian crosses the ego's road from the right kerb at a random time
# and walking speed (1.0 to 1.6 m/s, the usual range of crossing speeds).
name: crossing_pedestrian
description: A pedestrian crosses ahead of the ego with random speed and start; 20 s.
ts: 0.1
steps: 200
safety_radius: auto
ego:
  start: [1.75, 0.0]
  heading_deg: 90
  speed: 5.0
  length: 4.69
  width: 1.85
  reference:
    speed: 5.0
    spacing: 0.5
    route:
      - straight: 160
road:
  lateral_limits: [-0.825, 4.325]
  lines:
    - [[3.5, -10], [3.5, 170]]
    - [[0.0, -10], [0.0, 170]]
    - [[-3.5, -10], [-3.5, 170]]
agents:
  - name: pedestrian
    kind: pedestrian
    length: 0.6
    width: 0.6
    start: [5.5, 40.0]
    heading_deg: 180
    route:
      - straight: 40
    speed: {uniform: [1.0, 1.6]}
    speed_noise: {std: 0.1, tau: 1.0}
    start_time: {uniform: [3.0, 6.0]}
