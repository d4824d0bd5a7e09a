# More replicas when the batch work keeps CPU above 70% of the requests.
apiVersion: autoscaling/v2
kind: HorizontalPodAutoscaler
metadata:
  name: grasp-server
spec:
  scaleTargetRef:
    apiVersion: apps/v1
    kind: Deployment
    name: grasp-server
  minReplicas: 3
  maxReplicas: 12
  metrics:
    - type: Resource
      resource:
        name: cpu
        target:
          type: Utilization
          averageUtilization: 70
  behavior:
    scaleDown:
      stabilizationWindowSeconds: 300
