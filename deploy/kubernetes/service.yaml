# Headless: DNS returns every ready pod's address, so a client with the round_robin policy
# (grasp-client --address dns:///grasp-server.NAMESPACE.svc.cluster.local:50051) balances per
# call across replicas instead of pinning one HTTP/2 connection to one pod.
apiVersion: v1
kind: Service
metadata:
  name: grasp-server
  labels:
    app.kubernetes.io/name: grasp-server
spec:
  clusterIP: None
  selector:
    app.kubernetes.io/name: grasp-server
  ports:
    - name: grpc
      port: 50051
      targetPort: grpc
      appProtocol: grpc
    - name: http
      port: 8080
      targetPort: http
      appProtocol: http
    - name: metrics
      port: 9464
      targetPort: metrics
