"""PyBullet stand-in for the robots: pure world, actuator models and the sim_bridge node."""
