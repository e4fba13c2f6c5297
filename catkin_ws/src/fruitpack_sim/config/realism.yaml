# The field realism profile (`--realism field`, launch arg realism:=field): how the simulated
# cell departs from its nominal description, drawn per scene from a random stream of its own
# (fruitpack.sim.realism), so a nominal scene of a seed is the same whatever this file says.
# Only the simulation reads this file: the pipeline sees the nominal calibration, workcell and
# fruit files and, as on a real cell, measures the rest. Each range carries its source or its
# reason. Distances in metres, angles in degrees unless named otherwise.

camera_mount:
  # The true camera mount off the hand-eye calibration the TF publishes: a calibration's
  # residual (the calibration board's reprojection, a few tenths of a pixel at 0.5 m, is
  # about 1 mm; the brief asks for about 2 mm and 0.3 deg).
  translation_sigma: 0.002       # per axis, normal
  rotation_sigma_deg: 0.3        # per axis, normal

tray:
  # The tray set down by hand against end stops: a few mm and degrees off workcell.yaml's pose
  # (the grid detector measures it from the ArUco markers).
  translation_max: 0.005         # per axis, uniform within +-
  yaw_max_deg: 3.0

# The crate: drawn uniformly within workcell.yaml's crate.placement_tolerance (a crate pushed
# into a fixture, 1 cm and 1 deg), the tolerance the pipeline plans with.
crate_refill:
  # A shift's refilled crate put back by hand, not pushed into its fixture (issue 32's "a few cm
  # and degrees"; no published figure for a hand's placement was found): the loop measures it
  # (fruitpack.vision.crate_pose). Per axis and about its centre, uniform within +-, from
  # workcell.yaml's pose.
  translation_max: 0.02
  yaw_max_deg: 3.0

joint_encoders:
  # Offsets: an uncalibrated arm's zero references; 2e-4 rad on each of seven joints moves the
  # TCP by about 0.3 mm at the Panda's reach, within its 0.1 mm repeatability plus its absolute
  # accuracy of a few tenths of a mm (no datasheet figure for the offsets themselves).
  offset_sigma_rad: 0.0002
  # Noise of each sample (the Panda's encoders resolve far finer; this is the read-out's jitter).
  noise_sigma_rad: 0.00002

depth:
  # An L515-like depth image on top of the nominal one's noise and dropout (workcell.yaml camera).
  # Noise: 2.5 mm standard deviation at 1 m for a 95 % reflective target (L515 datasheet Rev 003
  # as quoted in librealsense issue #7236), growing linearly with range; a part of it correlated
  # over correlated_cell pixels (the nominal model's noise is independent per pixel).
  sigma_at_1m: 0.0025
  correlated_share: 0.5          # of the variance
  correlated_cell: 16            # px
  # Flying pixels: at a depth edge the L515 interpolates between the near and the far surface
  # ("tails" behind object edges, librealsense #7117, #11124). A pixel next to a jump of more
  # than edge_jump (workcell.yaml) takes a depth between the two with this probability.
  flying_pixel_probability: 0.5
  # Holes on dark surfaces: Intel's "Optimizing the L515 range" notes dark, poorly reflecting
  # materials give no depth. Below dark_luminance (of the rendered colour, 0-1) a pixel drops
  # with probability rising linearly to dark_dropout_max at black.
  dark_luminance: 0.15
  dark_dropout_max: 0.6
  # Grazing surfaces return little light: beyond grazing_deg between the ray and the surface
  # normal a pixel drops with probability grazing_dropout.
  grazing_deg: 75.0
  grazing_dropout: 0.5

colour:
  # Sensor noise of the colour image (8-bit counts, normal, per pixel and channel), the
  # exposure the auto-exposure settles on (a gain per scene), and the white balance (a gain
  # per channel per scene). Reason: a packing shed's mixed light; no figure cited.
  noise_sigma: 3.0
  exposure_gain: [0.75, 1.3]
  white_balance: 0.06            # per channel, uniform within +-

light:
  # The shed's light: a directional light from any azimuth, elevation_deg above the horizon,
  # its intensity and the ambient level within these (the nominal world: 0.5-0.8, 0.25-0.45).
  elevation_deg: [25.0, 90.0]
  diffuse: [0.35, 0.95]
  ambient: [0.15, 0.5]

fruit:
  # Per-instance size, mass, skin-on-pad friction and shape. Sizes are the kind's mean with a
  # standard deviation, clipped to [min, max]; mass follows the drawn volume at the nominal
  # world's density (a draw from fruit.yaml's mass range times the volume over the volume at the
  # nominal mean size); pad friction is uniform in fruit.yaml's pad_friction. Shapes are convex
  # meshes (MuJoCo collides any mesh as its convex hull): the kind's ellipsoid with radial lobes
  # of relative amplitude `lobes` (k lobes about the axis) and flattened poles (`flat_poles`,
  # share of the polar radius cut), all uniform within [0, value].
  apple:
    # Diameter: about Gala's; its spread from the weight CV of 16-28 % across varieties (Zhang &
    # Robson, "Fitting normal distributions to apple fruit"), a size CV of about a third of it.
    diameter: {mean: 0.073, sigma: 0.004, min: 0.062, max: 0.084}
    height_ratio: {mean: 0.90, sigma: 0.04, min: 0.80, max: 1.0}
    lobes: {k: 5, amplitude: 0.04}   # an apple's five calyx lobes
    flat_poles: 0.12
  orange:
    # cv. Thompson grade II: 84.1 x 77.4 x 75.5 mm, sphericity 0.92-0.95 (Sharifi et al. 2007,
    # Int. Agrophysics 21(4)); the nominal world's smaller orange keeps its mean, the ratio is theirs.
    diameter: {mean: 0.071, sigma: 0.004, min: 0.060, max: 0.082}
    height_ratio: {mean: 0.91, sigma: 0.03, min: 0.85, max: 1.0}
    lobes: {k: 3, amplitude: 0.015}
    flat_poles: 0.06
  lemon:
    # Lisbon and Eureka were measured (Baradaran Motie et al. 2014, Int. Food Res. J. 21(5)) but
    # we could not read their figures: the nominal ranges, with the lemon's pointed ends.
    diameter: {mean: 0.056, sigma: 0.003, min: 0.048, max: 0.064}
    height_ratio: {mean: 1.32, sigma: 0.06, min: 1.2, max: 1.5}
    lobes: {k: 2, amplitude: 0.02}
    flat_poles: 0.0
    pointed_poles: 0.12            # share of the polar radius added as a tip
  peach:
    # cv. Tabrizi: 61.1 x 60.3 x 59.2 mm, sphericity 0.96 (Emadi et al. 2011, World Appl. Sci.
    # J. 12(1)); the suture is a shallow lobe.
    diameter: {mean: 0.066, sigma: 0.003, min: 0.058, max: 0.074}
    height_ratio: {mean: 0.96, sigma: 0.02, min: 0.9, max: 1.0}
    lobes: {k: 2, amplitude: 0.03}
    flat_poles: 0.08
  banana:
    # Grand Nain (a Cavendish): length 169.9 +- 7.1 mm, width 37.8 +- 0.8 mm, thickness
    # 35.0 +- 1.0 mm ("Modelling the mass of banana fruit by geometrical attributes", Table 1,
    # authors unconfirmed); mass 139.7 +- 7.7 g. No curvature figure found: fruit.yaml's range.
    # The cross-section is a rounded polygon of `ridges` sides, flattened width / thickness.
    length: {mean: 0.170, sigma: 0.007, min: 0.150, max: 0.190}
    width: {mean: 0.0378, sigma: 0.0008, min: 0.035, max: 0.040}
    thickness: {mean: 0.0350, sigma: 0.0010, min: 0.032, max: 0.038}
    mass: {mean: 0.1397, sigma: 0.0077, min: 0.12, max: 0.16}
    ridges: 5

defects:
  # Skin defects (issue 33), per fruit of a graded kind (fruitpack_description/config/
  # grading.yaml), each kind independently: with probability `share` a fruit carries `count`
  # (uniform in [low, high]) round patches of `diameter` (uniform, m) on random sides; colour
  # RGB, blended with the skin's by `skin_share`. Sizes span the grades' limits (grading.yaml)
  # so that every grade occurs.
  apple:
    bruise:
      # Bruised fruit after harvest: 0.6 to 13 %, 7.1 % on average (a study cited in "Tips to
      # Reduce Bruising When Harvesting", Growing Produce). Diameters from 1/4 inch, the
      # smallest bruise WSU counted (Postharvest Information Network, "Reduce Apple Bruise
      # Damage": 2.6 such bruises a fruit from picking alone), to past serious damage (28.6 mm).
      # Colour: a darker patch of the skin's own colour (the bruises of University of Maryland
      # Extension's "Preventative Bruising Practices", Fig. 1); the brown is ours.
      share: 0.071
      count: [1, 3]
      diameter: [0.0064, 0.035]
      colour: [0.30, 0.18, 0.08]
      skin_share: 0.45
    rot:
      # Blue mould alone took 5 % of apples at the New York terminal market (Cappellini et al.
      # 1987, as cited in the chapter on apple storage diseases at doi 10.4324/9781351114233-16).
      # Colour: "decayed area brown, soft and watery, with a sharp margin" (WSU TFREC,
      # Postharvest Diseases: blue mold). Size: an early lesion, 8 to 30 mm across, which a
      # grader must catch before it spreads (ours: no figure found).
      share: 0.05
      count: [1, 1]
      diameter: [0.008, 0.030]
      colour: [0.42, 0.27, 0.12]
      skin_share: 0.0
    scar:
      # Healed scars (hail, limb rub): no incidence figure found; the rot's share stands in.
      # Light and russet-coloured (7 CFR 51.2340 distinguishes "smooth and light colored"
      # rubs from dark ones); sizes as the bruise's.
      share: 0.05
      count: [1, 2]
      diameter: [0.005, 0.030]
      colour: [0.66, 0.55, 0.36]
      skin_share: 0.2
