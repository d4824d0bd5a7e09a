# kubectl apply -k deploy/kubernetes
# Set the image your cluster can pull, e.g.:
#   kustomize edit set image grasp-server=registry.example.org/grasp-server:0.1.0
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
labels:
  - pairs:
      app.kubernetes.io/part-of: grasp
resources:
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
images:
  - name: grasp-server
    newTag: dev
