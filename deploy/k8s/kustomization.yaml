# kubectl apply -k deploy/k8s     (after building and pushing the image; see docs/operations.md)
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - service.yaml
  - statefulset.yaml
images:
  - name: magcal
    newName: registry.example.invalid/magcal   # your registry
    newTag: latest
