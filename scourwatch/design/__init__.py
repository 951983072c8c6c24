"""Planning a deployment: where the sensors go on a bridge and what they would see."""
