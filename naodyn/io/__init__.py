"""What leaves naodyn: the walk result format (``result``) and the NAOqi, Webots, CSV and NPZ exports (``export``)."""
