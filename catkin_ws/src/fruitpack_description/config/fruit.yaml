# Fruit kinds of the simulation: per-seed draws are uniform within these ranges.
# Sizes in metres (diameter for round fruit), mass in kg, colours RGB in [0, 1].
# bruise_force_n: contact force above which a fruit counts as bruised (damage metrics).
apple:
  shape: ellipsoid
  diameter: [0.068, 0.078]
  height_ratio: [0.85, 0.95]     # height / diameter
  mass: [0.15, 0.23]
  friction: [0.6, 0.9]
  colours: [[0.75, 0.08, 0.08], [0.55, 0.75, 0.15], [0.85, 0.55, 0.10]]
  bruise_force_n: 25.0
orange:
  shape: ellipsoid
  diameter: [0.066, 0.076]
  height_ratio: [0.92, 1.0]
  mass: [0.15, 0.22]
  friction: [0.5, 0.8]
  colours: [[0.95, 0.50, 0.05], [0.90, 0.42, 0.02]]
  bruise_force_n: 30.0
lemon:
  shape: ellipsoid
  diameter: [0.052, 0.060]       # across
  height_ratio: [1.25, 1.4]      # length / diameter, along the fruit's axis
  mass: [0.09, 0.14]
  friction: [0.5, 0.8]
  colours: [[0.95, 0.85, 0.10], [0.88, 0.82, 0.20]]
  bruise_force_n: 30.0
peach:
  shape: ellipsoid
  diameter: [0.060, 0.072]
  height_ratio: [0.9, 1.0]
  mass: [0.13, 0.20]
  friction: [0.7, 1.0]
  colours: [[0.95, 0.60, 0.35], [0.90, 0.45, 0.30]]
  bruise_force_n: 15.0
banana:
  shape: banana
  length: [0.16, 0.20]           # along the arc
  diameter: [0.032, 0.038]
  curvature: [2.5, 4.0]          # 1/m, of the arc
  segments: 6
  mass: [0.12, 0.18]
  friction: [0.6, 0.9]
  colours: [[0.95, 0.85, 0.20], [0.85, 0.80, 0.15]]
  stem: {length: 0.025, diameter: 0.012, colour: [0.35, 0.28, 0.12]}
  bruise_force_n: 12.0
