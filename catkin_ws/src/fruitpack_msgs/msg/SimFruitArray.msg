std_msgs/Header header
SimFruit[] fruit
