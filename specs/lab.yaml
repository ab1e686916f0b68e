# The ten-minute tutorial's world (docs/tutorial.md): a lab with a charger, a desk and a table.
formula: "F[0, 12] G[0, 2] desk & F[0, 25] charger & G !table"
workspace: {radius: 8}
start: [-6, -3]
regions:
  desk: {center: [4, 3], radius: 1}
  charger: {center: [-4, 4], radius: 0.8}
obstacles:
  table: {center: [0, 0], radius: 1.5}
  shelf: {center: [3, -3], radius: 1}
