# A revolute turret carrying a prismatic slide: A(q) = diag(m j2^2, m) is singular at
# j2 = 0, outside the joint range [0.2, 1] (test/control, test/integration).
name: slider
gravity: [0.0, 0.0, -9.81]
bodies:
  - name: base
    parent: null
  - name: turret
    parent: base
    joint: {name: j1, type: revolute, axis: [0, 0, 1], origin: [0, 0, 0], lower: -3.0,
            upper: 3.0, velocity: 3.0, effort: 50.0}
    mass: 0.0
    com: [0, 0, 0]
    inertia: {ixx: 0.0, iyy: 0.0, izz: 0.0}
  - name: slide
    parent: turret
    joint: {name: j2, type: prismatic, axis: [1, 0, 0], origin: [0, 0, 0], length: 1.0,
            lower: 0.2, upper: 1.0, velocity: 3.0, effort: 50.0}
    mass: 1.0
    com: [0, 0, 0]
    inertia: {ixx: 0.0, iyy: 0.0, izz: 0.0}
