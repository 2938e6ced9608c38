# The K-Team Koala of the paper (Section V: "Koala KTeam robots are 30 cm wide"), simplified to a
# differential drive: two driven wheels on one axle and a free spherical caster at the back.
# The robot's origin is the middle of the axle, on the ground; +x is forward. Lengths in metres,
# masses in kilograms. Read by the pybullet device (neurosim/devices/pybullet_robot/: schema.py reads it, body.py builds it).
type: differential_drive
name: koala
width: 0.30            # overall width, wheels included (the paper's robot width)
length: 0.32           # chassis length
body_height: 0.14      # chassis height
clearance: 0.03        # chassis bottom above the ground
body_x: -0.04          # chassis centre behind the axle (puts the weight on the caster)
wheel_radius: 0.06
wheel_width: 0.03
axle_track: 0.26       # distance between the wheel centres (width - wheel_width - a small gap)
caster_radius: 0.03
caster_x: -0.14        # caster centre, behind the axle
mass: 3.5              # chassis + batteries + camera
wheel_mass: 0.2
wheel_torque: 5.0      # maximum motor torque of each wheel, N m (velocity control)
wheel_friction: 1.0
max_wheel_speed: 25.0  # rad/s (1.5 m/s at the rim)
camera_height: 0.50    # the panoramic camera on its mast, above the ground
color: [0.25, 0.25, 0.3, 1.0]
