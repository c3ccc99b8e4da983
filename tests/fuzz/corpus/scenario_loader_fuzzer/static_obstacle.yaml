# A stopped car in the ego's lane on a straight two-lane road, with the
# opposing lane free to pass. Per seed: where the car stands.
name: static_obstacle
description: A stopped car in the ego lane with room to pass on the left; 20 s.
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
  lateral_limits: [-0.825, 4.325]   # no shoulder: the lane edge on the right
  lines:
    - [[3.5, -10], [3.5, 170]]
    - [[0.0, -10], [0.0, 170]]
    - [[-3.5, -10], [-3.5, 170]]
agents:
  - name: parked_car
    kind: car
    start: [1.75, 0.0]
    heading_deg: 90
    route:
      - straight: 200
    start_offset: {uniform: [35.0, 45.0]}
    speed: 0.0
