# rosdep keys of package.xml that rosdistro's rosdep/python.yaml did not define when this
# file was written. Each resolves to the PyPI package that requirements.txt pins.
# To let `rosdep install` resolve them:
#   echo "yaml file://$PWD/src/formation_follower/rosdep.yaml" | \
#     sudo tee /etc/ros/rosdep/sources.list.d/50-formation-follower.list && rosdep update
python3-rosbags-pip:
  debian:
    pip:
      packages: [rosbags]
  ubuntu:
    pip:
      packages: [rosbags]
