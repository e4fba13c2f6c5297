# Grades of packed fruit (issue 33): what decides a fruit's grade and its best side. The
# pipeline grades what it sees against these limits; the simulation grades its own truth with
# the same file (fruitpack.grading), so the two agree by construction on what a grade means.
#
# apple: after the U.S. Standards for Grades of Apples (7 CFR 51.300-51.303) with the bruise
# sizes of the Washington apple grades (WAC 16-403-174):
# - every grade is "free from decay" (7 CFR 51.300 to 51.303; UNECE FFV-50's minimum
#   requirements likewise exclude produce "affected by rotting"): any rot rejects a fruit;
# - U.S. Extra Fancy is "free from injury caused by bruises ... scars" (7 CFR 51.300), U.S.
#   Fancy "free from damage caused by bruises ... scars" (7 CFR 51.301); below them our third
#   grade, "utility", admits what is not serious damage (we could not read 7 CFR 51.303's text,
#   so that grade's rule is ours, on WAC 16-403-174's third size);
# - bruises (WAC 16-403-174): injury above 5/8 inch (15.9 mm) across, damage above 7/8 inch
#   (22.2 mm), serious damage above 1 1/8 inch (28.6 mm), or "any combination of lesser bruises"
#   that detracts more than one such bruise: here, the diameter of a circle of the kind's summed
#   area on the fruit;
# - scars: we found no apple figure in a text we could read; the bruise's diameters stand in.
#   (The kiwifruit table of 7 CFR 51.2340 puts light limb rubs' damage at 1/2 inch, within
#   these.)
# A fruit takes the best grade whose every limit it meets, else the last grade (a reject).
# Diameters in metres.
apple:
  grades: [extra_fancy, fancy, utility, reject]   # best first; the last one is the reject
  # Largest summed diameter of a defect kind for each grade but the reject; a kind whose list
  # is empty (rot) allows none at all.
  limits:
    bruise: {extra_fancy: 0.0159, fancy: 0.0222, utility: 0.0286}
    scar: {extra_fancy: 0.0159, fancy: 0.0222, utility: 0.0286}
    rot: {}
  best_side:
    # A fruit's best side is the direction on its skin farthest from any defect's edge (the
    # standards name none for a sound apple's top; the issue's rule: fewest and smallest
    # defects). It is "up" when the clearance round the top is within tolerance_deg of the best
    # the fruit allows, capped at the upper hemisphere (visible_half_angle_deg): a top that
    # shows no defect from above is as good as a perfect one.
    visible_half_angle_deg: 90.0
    tolerance_deg: 15.0
