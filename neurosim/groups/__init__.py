"""Group types, one module per family: core, coding, learning, fields, io, perac, motor, teachers, vision."""
