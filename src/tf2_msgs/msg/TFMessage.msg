# The transforms of /tf and /tf_static: each a TransformStamped from header.frame_id to child_frame_id.
# As upstream geometry2/tf2_msgs (Apache-2.0); its type hash is Jazzy's
# (RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087), comments count for none of it.
geometry_msgs/TransformStamped[] transforms
