# A sensor host's proof of who it is (msgs_schema.identity): its certificate from the network's CA
# and an ECDSA signature by the host's key over (node, sensor, stamp, certificate). The locator
# checks it against the CA and the current CRL; a sensor that fails is offline.
std_msgs/Header header
string node
string sensor
string certificate_pem
uint8[] signature
