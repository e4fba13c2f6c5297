# Fruit instances found in one colour image (fruitpack_perception/segmentation_node).
# Instance k (1-based, best score first) is pixel value k in `instances`; arrays index k - 1.
std_msgs/Header header                 # the colour image's stamp and frame
sensor_msgs/Image instances            # mono8, same size as the colour image, 0 = no fruit
string[] class_names                   # fruit kind of each instance
uint8[] class_ids                      # index of the kind in the model's classes
float32[] scores
sensor_msgs/RegionOfInterest[] boxes   # bounding box of each mask in image pixels
