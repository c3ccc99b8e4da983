name: r
ego:
  start: [0, 0]
  reference:
    route:
      - straight: 30
      - arc: {radius: 10, angle_deg: 90}
      - lane_change: {length: 20, offset: 3.5}
agents:
  - name: a
    start: [0, 10]
    speed: {uniform: [1.0, 2.0]}
    route:
      - straight: 20
