# grasp-server replicas. Shutdown, in order: the pod leaves the Service's endpoints and preStop
# sleeps 5 s so that clients and DNS notice; then SIGTERM: the server reports NOT_SERVING, refuses
# new calls and gives calls in flight GRASP_GRACE_PERIOD_S (20 s) to finish; Kubernetes kills it
# only after terminationGracePeriodSeconds (30 s = 5 + 20 + 5 of margin), counted from preStop.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: grasp-server
  labels:
    app.kubernetes.io/name: grasp-server
spec:
  replicas: 3
  selector:
    matchLabels:
      app.kubernetes.io/name: grasp-server
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: grasp-server
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9464"
        prometheus.io/path: /metrics
    spec:
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      containers:
        - name: grasp-server
          image: grasp-server
          imagePullPolicy: IfNotPresent
          args: ["--address", "0.0.0.0:50051", "--http-address", "0.0.0.0:8080",
                 "--metrics-address", "0.0.0.0:9464", "--grace-period", "20", "--log-format", "json"]
          env:
            - name: GRASP_THREADS    # = the CPU limit; 0 would count the node's cores
              value: "2"
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: http         # the HTTP/JSON API and the browser viewer
              containerPort: 8080
              protocol: TCP
            - name: metrics
              containerPort: 9464
              protocol: TCP
          resources:
            requests:
              cpu: 500m
              memory: 128Mi
            limits:
              cpu: "2"
              memory: 512Mi
          # Native gRPC probes on grpc.health.v1 (Kubernetes 1.24+): the health service stays open
          # when bearer tokens are required.
          startupProbe:
            grpc:
              port: 50051
            periodSeconds: 2
            timeoutSeconds: 1
            failureThreshold: 15
          readinessProbe:
            grpc:
              port: 50051
              service: grasp.v1.GraspService
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 1
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          lifecycle:
            preStop:
              exec:
                command: ["sleep", "5"]
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: [ALL]
