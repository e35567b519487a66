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
python3-dask-pip:
  debian:
    pip:
      packages: [dask]
  ubuntu:
    pip:
      packages: [dask]
python3-distributed-pip:
  debian:
    pip:
      packages: [distributed]
  ubuntu:
    pip:
      packages: [distributed]
python3-pyarrow-pip:
  debian:
    pip:
      packages: [pyarrow]
  ubuntu:
    pip:
      packages: [pyarrow]
python3-rerun-sdk-pip:
  debian:
    pip:
      packages: [rerun-sdk]
  ubuntu:
    pip:
      packages: [rerun-sdk]
python3-playwright-pip:
  debian:
    pip:
      packages: [playwright]
  ubuntu:
    pip:
      packages: [playwright]
python3-datafusion-pip:
  debian:
    pip:
      packages: [datafusion]
  ubuntu:
    pip:
      packages: [datafusion]
