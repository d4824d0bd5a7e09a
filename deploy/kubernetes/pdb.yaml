# Voluntary disruptions (node drains, upgrades) leave at least two replicas serving.
apiVersion: policy/v1
kind: PodDisruptionBudget
metadata:
  name: grasp-server
spec:
  minAvailable: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: grasp-server
